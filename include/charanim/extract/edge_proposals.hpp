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
// CIE Lab, the largest of the three channels', times `edge_gain` over its maximum and clipped at 1,
// thinned by non-maximum suppression across the gradient direction (on the clipped map: an edge
// above 1 / `edge_gain` of the maximum keeps the width of its plateau). The orientation map: the
// edge map's own orientation from its second derivatives, O = atan(E_yy · sign(−E_xy) / E_xx)
// mod π, as Edge Boxes' structured-edge front end computes it. The proposals: Edge Boxes'
// ranking (its default parameters), less the boxes under `min_share` or over `max_share` of
// the picture and those that reach two or more sides of the frame (a character is framed by
// background, cut off by one side at most); the first `count` are kept.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace charanim {

struct EdgeProposalOptions {
  int count = 2;            // proposals tried in the box choice (0 = none)
  int size = 100;           // long side, in pixels, of the picture they are found on
  double step = 0.65;       // Edge Boxes' sliding-window step (α: IoU of neighbouring windows)
  double min_share = 0.05;  // a box smaller than this share of the picture is no proposal
  double max_share = 0.5;   // nor one larger than this share
  double edge_gain = 2.0;   // the edge map: gradient magnitude × this / its maximum, clipped at 1
  double max_overlap = 0.5;  // a box overlapping a kept one by more (IoU) is passed over
  double padding = 0.10;    // a proposal is padded by this share of the long side before GrabCut
  // In the box choice a proposal counts this much less than its box_score: a box around a part
  // of the character (a coat without the head and skirt, whose colours the background also has)
  // can score about as well as the box around all of it. Measured with the box_score of
  // extract.cpp (tools/evaluate_extraction, mean IoU on masks/ (single-subject) / composites/):
  // 0.04 and 0.03 0.764 (0.812) / 0.836; 0.02, 0.015 and 0.01 0.764 (0.812) / 0.855, the
  // squirrel beside the lit rock found alone (0.475 → 0.952: its proposal scores 0.024 above the
  // 3 % box); 0 0.764 (0.812) / 0.854, the troll's proposal (0.006 above the inner box) winning
  // with less of him (0.854 → 0.832). 0.015 lies mid-way between those two flips (from the
  // candidates' score gaps, every margin from 0.006 to 0.023 makes the same choices there).
  // Two-pose EPE and mirror mode's ghosting ratio (issue 6's guards) are the same at 0.04, 0.02
  // and 0.015 (2.422 px, 0.793).
  double margin = 0.015;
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
