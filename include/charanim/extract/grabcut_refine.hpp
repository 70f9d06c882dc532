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
// full-size boundary is then solved again by GrabCut at full size in a band around it
// (band_refine, `band`) and softened by soft_alpha()'s guided filter. Every GrabCut here is
// grabcut_solve (grabcut_solve.hpp): cv::grabCut's models and energy, only the free pixels as
// graph nodes, the max-flow reused from one iteration to the next; at working size and in the
// band the colour models' k-means starts on every 4th pixel of each label (`start_step`,
// `band_start_step`), the quick passes' on every pixel.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace charanim {

struct GrabCutRefineOptions {
  int rect_iterations = 3;        // GrabCut iterations from the box
  // GrabCut iterations with the region constraints. Measured (`evaluate_extraction --no-peer
  // --config F`: mean IoU composites/, masks/ single-subject, median ms composites/ / masks/;
  // issue 6's guards): 2: 0.8532, 0.8122, 259 / 258 ms, EPE 2.422 px, ghosting 0.796 (RBF
  // 0.797); 1: 0.8522, 0.8068, 247 / 250 ms, EPE 2.421 px, ghosting 0.780 (RBF 0.794).
  int mask_iterations = 1;
  double interior_erosion = 0.015;// erosion of region interiors, share of the long side (≥ 1 px)
  bool constrain = true;          // run the constrained second pass
  // The eroded background regions become definite background too (extract.cpp; a --mask's
  // outside always does). Off: a part of the character in colours of a background region (dark
  // boots like the rock's shadows, a hat like the sky) was held out by it wherever the first
  // pass had left it out. Mean IoU on masks/ (single-subject) and composites/, no band: on
  // 0.755 (0.801) / 0.832, off 0.761 (0.809) / 0.833.
  bool background_regions = false;
  bool init_with_regions = false; // first pass from `likely_fg` inside the box (else the bare box); measured: composites 0.456 → 0.481 mean IoU, off until measured on masks
  double piece_fraction = 0.1;    // a piece of the result joins the largest if ≥ this × its area (1 = largest only)
  double piece_gap = 0.04;        // … and within this share of the long side of the kept pieces
  // Holes in the result up to this × its area are filled (0 = none): an eye white as light as
  // the sky is part of the character, and so is a button like the wall (the drawn cartoon:
  // IoU 0.985, eye whites inside); a gap between an arm and the body is larger and stays open.
  double hole_fraction = 0.02;
  // Full-size refinement (band_refine): half-width of the band around the upsampled boundary
  // where GrabCut runs again at full size, share of the long side (0 = none), and its iterations.
  // Mean IoU on masks/ (single-subject) / composites/ and the median time ratio to GrabCut with
  // the true box on composites/: no band 0.761 (0.809) / 0.833, 0.50; 0.02 × 1 iteration 0.764
  // (0.812) / 0.836, 0.60; 0.02 × 2 0.765 (0.813) / 0.835; 0.04 × 2 (with the background regions)
  // 0.761 (0.808) / 0.839. The working-size pass run at full size instead (with the background
  // regions, no band) gives 0.767 (0.815) / 0.847; with no region constraints at all, 0.775
  // (0.824) / 0.856 at a time ratio of 0.92. The band costs about a fifth more time.
  // scripts/evaluate.sh with and without it (at commits 62f59d9, d43e85c, when cv::grabCut ran
  // on the band's bounding box, every pixel of it a graph node): median time ratio on masks/ /
  // composites/ 0.62 / 0.61 against 0.46 / 0.51; only the band's pixels are nodes now
  // (bench/extract_benchmark BM_BandRefine against BM_GrabCutOnBandBox). But without it
  // the mattes of the portraits move so that mirror mode's median ghosting ratio (issue 6's
  // guard, at most 0.8) goes 0.793 → 0.801, behind the circular RBF's 0.798, and two-pose EPE
  // 2.218 → 2.347 px.
  double band = 0.02;
  int band_iterations = 1;
  // The band's colour models start from k-means on every band_start_step-th pixel of each label
  // in its box (grabcut_solve's start_step; 1 = every pixel, as cv::grabCut); the iteration's
  // assignment and refit then take every pixel. The k-means over a large character's box was the
  // band's largest cost (30–39 ms of 61–114 on the happy boy, the peasant and alphamatting_GT16).
  // `evaluate_extraction --no-peer --config F` (mean IoU composites/, masks/ (single-subject),
  // median extraction ms composites/ / masks/) and issue 6's guards (two-pose mean EPE ≤ 2.5 px;
  // mirror median ghosting ≤ 0.8 and below the circular RBF's):
  //   1: 0.8551, 0.7643 (0.8125), 295 / 284 ms; EPE 2.422, ghosting 0.793 (RBF 0.797)
  //   2: 0.8551, 0.7643 (0.8125), 269 / 276 ms; EPE 2.340, ghosting 0.789 (RBF 0.786: behind)
  //   4: 0.8544, 0.7642 (0.8124), 265 / 265 ms; EPE 2.313, ghosting 0.799 (RBF 0.803)
  //   8: 0.8548, 0.7644 (0.8122), 262 / 262 ms; EPE 2.533 (over)
  int band_start_step = 4;
  // The same for the passes at working size (grabcut_refine): k-means on every start_step-th
  // pixel of each label. Measured as band_start_step (with it at 4): 1: 0.8544, 0.7642 (0.8124),
  // 261 / 266 ms; 4: 0.8532, 0.7641 (0.8122), 257 / 256 ms; EPE 2.422, ghosting 0.796 (RBF 0.797).
  int start_step = 4;
  std::optional<std::string> validate() const;
};

struct GrabCutPairs;  // grabcut_solve.hpp

struct GrabCutInput {
  cv::Mat bgr;            // CV_8UC3 working-size picture
  cv::Rect box;           // box of the character (working size)
  cv::Mat sure_fg;        // CV_8U 255 = a character region (eroded here), may be empty
  cv::Mat sure_bg;        // CV_8U 255 = a background region (eroded here), may be empty
  cv::Mat likely_fg;      // CV_8U 255 = probably the character (first pass GC_PR_FGD), may be empty
  cv::Mat coarse_fg;      // CV_8U 255 = the first pass's character found at a smaller size, may be empty:
                          // when given, it replaces the first pass (any size, resized here)
  const GrabCutPairs* pairs = nullptr;  // `bgr`'s pair weights when several passes share
                                        // them (grabcut_solve.hpp), may be null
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
// box fits them, except that the models' k-means starts on every `band_start_step`-th pixel of
// each label. With `band_start_step` 1 the matte is the one cv::grabCut on the box gives
// (grabcut_solve.hpp: up to a choice among equal minimum cuts). The small copy cannot hold what is
// a pixel or two wide there (a thin leg, a hand, the gap under an arm); the band takes back what
// lies near the coarse boundary. Then character_pieces and without_small_holes as in
// grabcut_refine. Returns `hard` when the band is 0 or one label has no pixel in the band's box.
cv::Mat band_refine(const cv::Mat& bgr, const cv::Mat& hard, const GrabCutRefineOptions& options);

// The character's pieces of a hard mask: its largest 8-connected piece, joined by every piece of
// at least `piece_fraction` × that area within `piece_gap` × the long side of a kept piece.
// Throws Error(nothing_to_animate) when the mask is empty.
cv::Mat character_pieces(const cv::Mat& hard, double piece_fraction, double piece_gap);

// `hard` with every hole (a 4-connected piece of background that does not reach the frame) of
// at most `hole_fraction` × the mask's area filled.
cv::Mat without_small_holes(const cv::Mat& hard, double hole_fraction);

}  // namespace charanim
