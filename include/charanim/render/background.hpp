#pragma once
// The background plate the character is composited over.
//
// FIRST FORM: the original picture with the character's area filled by cv::inpaint (Telea),
// solved at a reduced size for speed and pasted into the hole at full size. Other plates
// (keep, transparent, a colour, an image) come with the render stage proper.

#include <opencv2/core.hpp>

namespace charanim {

struct BackgroundOptions {
  int working_size = 512;    // long side at which the hole is filled
  double hole_grow = 0.01;   // the hole is the character grown by this × the picture's long side
  double inpaint_radius = 5; // cv::inpaint radius at working size
};

// BGR plate: `bgr` with the area where `alpha` > 0 (grown) filled from its surroundings.
cv::Mat inpaint_background(const cv::Mat& bgr, const cv::Mat& alpha,
                           const BackgroundOptions& options = {});

}  // namespace charanim
