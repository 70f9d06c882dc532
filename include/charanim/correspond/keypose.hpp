#pragma once
// Key poses (paper §5, §6). Key pose A is the extracted character; key pose B is, by default, A
// with the moving part mirrored about that part's vertical centre line.
//
// FIRST FORM: the moving part is the whole character (its bounding box). Head detection and
// user-chosen parts come with the correspondence stage.

#include <opencv2/core.hpp>

#include "charanim/core/image.hpp"
#include "charanim/extract/extract.hpp"

namespace charanim {

// One key pose as a layer the size of the picture.
struct KeyPose {
  cv::Mat bgr;    // CV_8UC3 colour (meaningful where alpha > 0)
  cv::Mat alpha;  // CV_8UC1 coverage
};

struct KeyPoses {
  KeyPose a;
  KeyPose b;
  cv::Rect part;  // the moving part, in pixels
};

// B = A with the pixels of `part` mirrored about the part's vertical centre line,
// x ↦ part.x + (part.x + part.width − 1) − x; outside `part`, B = A.
KeyPoses make_mirror_poses(const Image& image, const Matte& matte, const cv::Rect& part);

// The mirror of a point about `part`'s vertical centre line.
inline double mirror_x(double x, const cv::Rect& part) {
  return 2.0 * part.x + part.width - 1.0 - x;
}

}  // namespace charanim
