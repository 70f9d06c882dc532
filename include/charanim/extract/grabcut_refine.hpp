#pragma once
// GrabCut (Rother, Kolmogorov & Blake 2004, the paper's [17]) driven by the Chan–Vese regions,
// paper §4: the bounding box of the character regions starts GrabCut with no user input; then
// the regions constrain it — eroded interiors of the character regions become definite
// foreground, the outside of the box and the eroded background regions definite
// background — and GrabCut runs again with the updated colour models (GC_INIT_WITH_MASK).
//
// The first pass: outside the box is definite background as with GC_INIT_WITH_RECT. When
// `likely_fg` is given (and `init_with_regions`), the inside of the box does not start as all
// "probably foreground": only the likely character pixels do, the rest of the box starts
// GC_PR_BGD, so the first colour models already see the background colours inside the box
// (all labels inside the box stay free; only the initial models differ from a bare rectangle).
//
// Speed (coarse-to-fine): GrabCut's first pass from a bare box is its slow part (the first
// max-flow, on colour models that know nothing yet, costs several later passes). When
// `coarse_fg` is given — the character from a first pass on a smaller copy, which the box choice
// in extract.cpp has already run — it is upsampled to start the constrained pass as GC_PR_FGD
// and the first pass is skipped. Both passes run on a reduced copy (`working_size`); the
// full-size boundary is then recovered by soft_alpha()'s guided filter in a band around it.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace charanim {

struct GrabCutRefineOptions {
  int rect_iterations = 3;        // GrabCut iterations from the box
  int mask_iterations = 2;        // GrabCut iterations with the region constraints
  double interior_erosion = 0.015;// erosion of region interiors, share of the long side (≥ 1 px)
  bool constrain = true;          // run the constrained second pass
  bool init_with_regions = false; // first pass from `likely_fg` inside the box (else the bare box); measured: composites 0.456 → 0.481 mean IoU, off until measured on masks
  double piece_fraction = 0.1;    // a piece of the result joins the largest if ≥ this × its area (1 = largest only)
  double piece_gap = 0.04;        // … and within this share of the long side of the kept pieces
  // Holes in the result up to this × its area are filled (0 = none): an eye white as light as
  // the sky is part of the character, and so is a button like the wall (the drawn cartoon:
  // IoU 0.985, eye whites inside); a gap between an arm and the body is larger and stays open.
  double hole_fraction = 0.02;
  std::optional<std::string> validate() const;
};

struct GrabCutInput {
  cv::Mat bgr;            // CV_8UC3 working-size picture
  cv::Rect box;           // box of the character (working size)
  cv::Mat sure_fg;        // CV_8U 255 = a character region (eroded here), may be empty
  cv::Mat sure_bg;        // CV_8U 255 = a background region (eroded here), may be empty
  cv::Mat likely_fg;      // CV_8U 255 = probably the character (first pass GC_PR_FGD), may be empty
  cv::Mat coarse_fg;      // CV_8U 255 = the first pass's character found at a smaller size, may be empty:
                          // when given, it replaces the first pass (any size, resized here)
};

// Returns the hard matte (CV_8U 0/255) at working size: GrabCut's foreground, in its largest
// connected piece and the pieces near it (character_pieces), with small holes filled when
// `hole_fraction` > 0 (without_small_holes). Throws Error(nothing_to_animate) when GrabCut keeps
// nothing.
cv::Mat grabcut_refine(const GrabCutInput& input, const GrabCutRefineOptions& options);

// The character's pieces of a hard mask: its largest 8-connected piece, joined by every piece of
// at least `piece_fraction` × that area within `piece_gap` × the long side of a kept piece.
// Throws Error(nothing_to_animate) when the mask is empty.
cv::Mat character_pieces(const cv::Mat& hard, double piece_fraction, double piece_gap);

// `hard` with every hole (a 4-connected piece of background that does not reach the frame) of
// at most `hole_fraction` × the mask's area filled.
cv::Mat without_small_holes(const cv::Mat& hard, double hole_fraction);

}  // namespace charanim
