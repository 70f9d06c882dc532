#pragma once
// Object proposals from edges for the box choice (extract.hpp, step 2): Edge Boxes (Zitnick &
// Dollár, "Edge Boxes: Locating Object Proposals from Edges", ECCV 2014; OpenCV contrib's
// ximgproc::EdgeBoxes). A box that wholly encloses many edge contours and is crossed by few
// likely holds one object. An outlined, drawn character is such an object even where a second
// distinct thing stands beside it (a lit rock face behind a pasted cartoon): the colour regions
// take both in, and so does every box centred in the frame, but a proposal can hold the
// character alone.
//
// The edge map: the gradient magnitude (Sobel, after a Gaussian of σ = 1 px) of the picture in
// CIE Lab, the largest of the three channels', times a gain over its maximum and clipped at 1,
// thinned by non-maximum suppression across the gradient direction (on the clipped map: an edge
// above 1 / gain of the maximum keeps the width of its plateau). The orientation map: the
// edge map's own orientation from its second derivatives, O = atan(E_yy · sign(−E_xy) / E_xx)
// mod π, as Edge Boxes' structured-edge front end computes it. The proposals: Edge Boxes'
// ranking (its default parameters), less the boxes under 5 % or over half of
// the picture and those that reach two or more sides of the frame (a character is framed by
// background, cut off by one side at most); the first `count` distinct ones are kept.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace charanim {

struct EdgeProposalOptions {
  int count = 2;  // proposals tried in the box choice (0 = none)
  std::optional<std::string> validate() const;
};

// The thinned edge map (CV_32F in [0, 1]) of `bgr` (CV_8UC3), the gradient magnitude times
// `gain` over its maximum, and, when `orientation` is given, its orientation map (CV_32F,
// radians in [0, π)).
cv::Mat proposal_edges(const cv::Mat& bgr, double gain, cv::Mat* orientation = nullptr);

// Up to `options.count` proposal boxes in `bgr`'s pixels, best first (fewer when Edge Boxes finds
// fewer that fit; none on a picture without edges).
std::vector<cv::Rect> edge_box_proposals(const cv::Mat& bgr, const EdgeProposalOptions& options);

}  // namespace charanim
