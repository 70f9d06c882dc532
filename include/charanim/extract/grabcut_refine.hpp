#pragma once
// GrabCut (Rother, Kolmogorov & Blake 2004, the paper's [17]) driven by the Chan–Vese regions,
// paper §4: the bounding box of the character regions starts GrabCut (GC_INIT_WITH_RECT, no user
// input); then the regions constrain it — eroded interiors of the character regions become
// definite foreground, the outside of the box and the eroded background regions definite
// background — and GrabCut runs again with the updated colour models (GC_INIT_WITH_MASK).
//
// Speed: both passes run on a reduced copy (`working_size`); the full-size boundary is then
// recovered by soft_alpha()'s guided filter in a band around it (coarse-to-fine).

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace charanim {

struct GrabCutRefineOptions {
  int rect_iterations = 3;        // GrabCut iterations from the box
  int mask_iterations = 2;        // GrabCut iterations with the region constraints
  double interior_erosion = 0.015;// erosion of region interiors, share of the long side (≥ 1 px)
  bool constrain = true;          // run the constrained second pass
  std::optional<std::string> validate() const;
};

struct GrabCutInput {
  cv::Mat bgr;            // CV_8UC3 working-size picture
  cv::Rect box;           // box of the character (working size)
  cv::Mat sure_fg;        // CV_8U 255 = a character region (eroded here), may be empty
  cv::Mat sure_bg;        // CV_8U 255 = a background region (eroded here), may be empty
};

// Returns the hard matte (CV_8U 0/255) at working size: the largest connected piece of GrabCut's
// foreground. Throws Error(nothing_to_animate) when GrabCut keeps nothing.
cv::Mat grabcut_refine(const GrabCutInput& input, const GrabCutRefineOptions& options);

}  // namespace charanim
