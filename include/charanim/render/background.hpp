#pragma once
// The background plate the character is composited over.
//
//   inpaint      the original picture with the character's area filled, solved at a reduced size
//                for speed and pasted into the hole at full size. Along the character's edge
//                (which shows in every frame) cv::inpaint (Telea's diffusion) continues the
//                colours beside it; where the character is opaque, away from its edge (hidden
//                until the character moves off it), fill = exemplar (default) puts OpenCV
//                contrib xphoto's shift-map inpainting, which copies patches of the
//                surroundings (rock stays rock, grass stays grass) where diffusion leaves a
//                smooth smear; fill = telea uses the diffusion there too
//   keep         the original picture unchanged (the still character stays visible behind)
//   transparent  nothing: frames carry straight alpha (WebP, PNG, GIF transparency)
//   #rrggbb      a flat colour
//   IMAGE        a picture, resized to the frame (the caller decodes it; see make_background_plate)

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace charanim {

enum class PlateKind { inpaint, keep, transparent, colour, image };

struct BackgroundOptions {
  std::string plate = "inpaint";  // inpaint | keep | transparent | #rrggbb | path of a picture
  std::string fill = "exemplar";  // inpaint: exemplar (xphoto shift-map) | telea (cv::inpaint)
  std::optional<std::string> validate() const;
};

struct PlateSpec {
  PlateKind kind = PlateKind::inpaint;
  cv::Scalar colour;  // BGR, for PlateKind::colour
  std::string path;   // for PlateKind::image
};

// Parses BackgroundOptions::plate. Anything that is not a keyword or a #rrggbb colour is a path.
// Throws Error(usage) for a malformed colour ("#12345").
PlateSpec parse_plate(const std::string& plate);

// BGR plate: `bgr` with the area where `alpha` > 0 (grown) filled from its surroundings.
cv::Mat inpaint_background(const cv::Mat& bgr, const cv::Mat& alpha,
                           const BackgroundOptions& options = {});

// The plate for `options`: CV_8UC3 for opaque plates, CV_8UC4 (all zero) for transparent.
// `picture` is the decoded plate picture for PlateKind::image (BGR, any size; resized to the
// frame with INTER_AREA or INTER_LINEAR), ignored otherwise.
cv::Mat make_background_plate(const cv::Mat& bgr, const cv::Mat& alpha,
                              const BackgroundOptions& options, const cv::Mat& picture = {});

}  // namespace charanim
