#pragma once
// GrabCut (Rother, Kolmogorov & Blake 2004, the paper's [17]) driven by the Chan–Vese regions,
// paper §4: the bounding box of the character regions starts GrabCut with no user input; then
// the regions constrain it — eroded interiors of the character regions become definite
// foreground where the first pass agrees, the outside of the box definite background — and
// GrabCut runs again with the updated colour models (GC_INIT_WITH_MASK). The background regions
// are left free: a part of the character in their colours (dark boots like a rock's shadows)
// would be held out wherever the first pass had left it out.
//
// The first pass: outside the box is definite background as with GC_INIT_WITH_RECT.
//
// Speed (coarse-to-fine): GrabCut's first pass from a bare box is its slow part (the first
// max-flow, on colour models that know nothing yet, costs several later passes). When
// `coarse_fg` is given — the character from a first pass on a smaller copy, which the box choice
// in extract.cpp has already run — it is upsampled to start the constrained pass as GC_PR_FGD
// and the first pass is skipped. Both passes run on a reduced copy (the working size); the
// full-size boundary is then solved again by GrabCut at full size in a band around it
// (band_refine, `band`) and softened by soft_alpha()'s guided filter. Every GrabCut here is
// grabcut_solve (grabcut_solve.hpp): cv::grabCut's models and energy, only the free pixels as
// graph nodes, the max-flow reused from one iteration to the next; at working size and in the
// band the colour models' k-means starts on every 4th pixel of each label (`start_step`), the
// quick passes' on every pixel.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace charanim {

struct GrabCutRefineOptions {
  int rect_iterations = 3;  // GrabCut iterations from the box (the first pass)
  int mask_iterations = 1;  // GrabCut iterations with the region constraints (paper §4)
  // Holes in the result up to this × its area are filled (0 = none): an eye white as light as
  // the sky is part of the character, and so is a button like the wall; a gap between an arm and
  // the body is larger and stays open.
  double hole_fraction = 0.02;
  // Full-size refinement (band_refine): half-width of the band around the upsampled boundary
  // where GrabCut runs again at full size, share of the long side (0 = none), and its iterations.
  double band = 0.02;
  int band_iterations = 1;
  std::optional<std::string> validate() const;
};

// The k-means start of the colour models on every 4th pixel of each label (grabcut_solve's
// start_step) at working size and in the band: a quarter of the cost of the start on every pixel,
// with mattes that differ from it in a few boundary pixels.
constexpr int kSubsampledStart = 4;

struct GrabCutPairs;  // grabcut_solve.hpp

struct GrabCutInput {
  cv::Mat bgr;            // CV_8UC3 working-size picture
  cv::Rect box;           // box of the character (working size)
  cv::Mat sure_fg;        // CV_8U 255 = a character region (eroded here), may be empty
  cv::Mat sure_bg;        // CV_8U 255 = definite background (eroded here), may be empty
  cv::Mat certain_fg;     // CV_8U 255 = the character whatever the first pass says (a face's
                          // core), not eroded, may be empty
  cv::Mat coarse_fg;      // CV_8U 255 = the first pass's character found at a smaller size, may be empty:
                          // when given, it replaces the first pass (any size, resized here)
  const GrabCutPairs* pairs = nullptr;  // `bgr`'s pair weights when several passes share
                                        // them (grabcut_solve.hpp), may be null
  int start_step = kSubsampledStart;    // the colour models' k-means start (grabcut_solve)
  bool first_pass_only = false;         // stop after the first pass (the box choice's quick
                                        // passes; `coarse_fg` must be empty)
};

// Returns the hard matte (CV_8U 0/255) at working size: GrabCut's foreground, in its largest
// connected piece and the pieces near it (character_pieces), with small holes filled when
// `hole_fraction` > 0 (without_small_holes). Throws Error(nothing_to_animate) when GrabCut keeps
// nothing.
cv::Mat grabcut_refine(const GrabCutInput& input, const GrabCutRefineOptions& options);

// Coarse-to-fine, the fine step: `hard` (CV_8U 0/255 at `bgr`'s size, upsampled from a solve on a
// smaller copy) is refined at full size by GrabCut's energy in a band of `options.band` × the long
// side on either side of its boundary (`band_iterations` of GrabCut's model refit and cut):
// inside the band the labels are free (starting from `hard`'s), beyond it they are fixed — the
// character's interior foreground, the rest background. Only the band's pixels are graph nodes
// (src/extract/band_refine.cpp; cv::grabCut would make every pixel of the band's bounding box
// one); the colour models and β are fitted on the band's bounding box as cv::grabCut given that
// box fits them, except that the models' k-means starts on every `start_step`-th pixel of
// each label. With `start_step` 1 the matte is the one cv::grabCut on the box gives
// (grabcut_solve.hpp: up to a choice among equal minimum cuts). The small copy cannot hold what is
// a pixel or two wide there (a thin leg, a hand, the gap under an arm); the band takes back what
// lies near the coarse boundary. Then character_pieces and without_small_holes as in
// grabcut_refine, the pieces that touch `certain` (may be empty) kept too. Returns `hard` when
// the band is 0 or one label has no pixel in the band's box.
cv::Mat band_refine(const cv::Mat& bgr, const cv::Mat& hard, const GrabCutRefineOptions& options,
                    int start_step = kSubsampledStart, const cv::Mat& certain = {});

// The connected pieces of `hard` that touch `certain` (CV_8U, same size).
cv::Mat pieces_touching(const cv::Mat& hard, const cv::Mat& certain);

// The character's pieces of a hard mask: its largest 8-connected piece, joined by every piece of
// at least `piece_fraction` × that area within `piece_gap` × the long side of a kept piece
// (piece_fraction 0 or 1: the largest piece alone). The defaults bring back a head parted from
// the body by a scarf and leave specks and far-off objects out.
// Throws Error(nothing_to_animate) when the mask is empty.
cv::Mat character_pieces(const cv::Mat& hard, double piece_fraction = 0.1, double piece_gap = 0.04);

// `hard` with every hole (a 4-connected piece of background that does not reach the frame) of
// at most `hole_fraction` × the mask's area filled.
cv::Mat without_small_holes(const cv::Mat& hard, double hole_fraction);

}  // namespace charanim
