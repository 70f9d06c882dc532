#pragma once
// GrabCut's iterations (Rother, Kolmogorov & Blake 2004, the paper's [17]) on a mask of GrabCut
// labels, solved as cv::grabCut(bgr, mask, {}, bgd, fgd, iterations, GC_INIT_WITH_MASK) solves
// them — the same colour models, the same energy, the same labels — at less cost:
//  - only the free pixels (GC_PR_BGD, GC_PR_FGD) are graph nodes; a definite pixel next to a
//    free one adds that pair's smoothness weight to the free pixel's terminal weight towards the
//    definite label (cv::grabCut holds every pixel as a node, the definite ones tied to their
//    terminal by 9γ, more than a node's n-links can ever outweigh, so they never change side and
//    the minimum cut is the same);
//  - the max-flow is Boykov & Kolmogorov's own library (maxflow 3, Debian's libmaxflow), and
//    from the second iteration on it starts from the previous iteration's flow and search trees
//    (Kohli & Torr's dynamic graph cuts): between iterations only the terminal weights change,
//    by the new colour models, and the residual graph is reparametrised by those changes
//    instead of being built and solved anew.
// The per-pixel work (component assignment, data terms, smoothness weights) runs on all cores;
// each pixel writes its own element, so the result does not depend on the number of threads.

#include <opencv2/core.hpp>

namespace charanim {

// Runs `iterations` GrabCut iterations on `mask` (CV_8U, cv::GC_* labels, the size of `bgr`,
// CV_8UC3): colour models from k-means on each label's pixels (KMEANS_PP, 10 iterations, the
// background's first, with cv::theRNG() as cv::grabCut uses it), then per iteration one hard
// assignment of each pixel to its likeliest component, a refit, and the minimum cut of eq. 11's
// energy (γ = 50, β from `bgr`'s neighbouring pairs). The free pixels get the labels of the cut.
// Throws Error(nothing_to_animate) when a label has no pixel to learn from (where cv::grabCut
// throws too).
//
// `pairs`, when given, are `bgr`'s (GrabCutPairs below): passes that share a picture compute its
// pair weights once; the labels are the same bytes either way.
//
// `start_step` > 1 runs the first k-means of each label on every start_step-th of its pixels in
// raster order (a regular subsample; the first iteration's assignment and refit then take every
// pixel): the colour models start from fewer samples than cv::grabCut's, so the labels are no
// longer cv::grabCut's. 1 is cv::grabCut's start.
struct GrabCutPairs;
void grabcut_solve(const cv::Mat& bgr, cv::Mat& mask, int iterations,
                   const GrabCutPairs* pairs = nullptr, int start_step = 1);

// The smoothness term's pair weights of a picture (eq. 11): β of its neighbouring pairs and,
// at each pixel, the weights γ / dist · exp(−β ‖z_m − z_n‖²) of its pairs with the four
// neighbours behind it in raster order (left, up-left, up, up-right; 0 beyond the picture). They
// depend on the picture alone, so the box choice's six quick passes on one small copy share
// them (4 exponentials per pixel once, instead of up to 8 per free pixel in every pass).
struct GrabCutPairs {
  explicit GrabCutPairs(const cv::Mat& bgr);  // CV_8UC3
  cv::Mat weights;                            // CV_64FC4, the size of the picture
  double beta;
};

}  // namespace charanim
