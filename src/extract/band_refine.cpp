// band_refine: GrabCut's energy solved again at full size on a band around the boundary of a matte
// found at a smaller size (the coarse-to-fine scheme's last step).
//
// The energy is GrabCut's (grabcut_solve.cpp: eq. 8–9 and 11 of Rother, Kolmogorov & Blake
// 2004). What cv::grabCut cannot do is solve it on a band: its graph holds a node for every pixel
// of its rectangle, so refining a band around a large character costs a max-flow over the
// character's whole box. Here the band's pixels are GrabCut's free labels and the rest of the
// band's bounding box keeps its label as a definite one, so only the band's pixels are nodes
// (grabcut_solve); a band pixel next to a fixed pixel outside the band gets that pair's
// smoothness weight as a terminal weight towards the fixed pixel's label, which is the same
// energy with the fixed labels substituted.
//
// The colour models are fitted as cv::grabCut fits them from a mask, on the same pixels — the
// band's bounding box: k-means (KMEANS_PP, 10 iterations) per label, the background's first, then
// per iteration one hard assignment of each pixel to its likeliest component and a refit; β is
// that box's too. One departure: the k-means runs on every start_step-th pixel of each label, and
// the assignment and refit on all of them. With start_step 1 the matte is the one cv::grabCut on
// the box gives (up to a choice among equal minimum cuts, which flat colours can make:
// grabcut_solve.cpp), at the cost of a max-flow over the band instead of the box.

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/extract/grabcut_refine.hpp"
#include "charanim/extract/grabcut_solve.hpp"

namespace charanim {

cv::Mat band_refine(const cv::Mat& bgr, const cv::Mat& hard, const GrabCutRefineOptions& o,
                    int start_step, const cv::Mat& certain) {
  ensure_valid(o);
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && hard.type() == CV_8UC1 && hard.size() == bgr.size());
  const int b = static_cast<int>(std::lround(o.band * std::max(bgr.cols, bgr.rows)));
  if (b < 1 || cv::countNonZero(hard) == 0) return hard;
  // Distance of each pixel to the other label: within b of the boundary is the band.
  cv::Mat d_in, d_out;
  cv::distanceTransform(hard, d_in, cv::DIST_L2, 3);
  cv::distanceTransform(~hard, d_out, cv::DIST_L2, 3);
  const cv::Mat band_full = (hard & (d_in <= b)) | (~hard & (d_out <= b));
  // The band's bounding box: the picture cv::grabCut would be given (a band pixel on its edge has
  // no neighbours beyond it).
  const cv::Rect roi = cv::boundingRect(band_full);
  if (roi.width < 2 || roi.height < 2) return hard;
  const cv::Mat band = band_full(roi);
  cv::Mat labels(roi.size(), CV_8U, cv::Scalar(cv::GC_BGD));
  labels.setTo(cv::GC_FGD, hard(roi));
  labels.setTo(cv::GC_PR_BGD, band & ~hard(roi));
  labels.setTo(cv::GC_PR_FGD, band & hard(roi));
  try {
    grabcut_solve(bgr(roi), labels, o.band_iterations, nullptr, start_step);
  } catch (const Error&) {
    return hard;  // a label with no pixel in the box: nothing to learn, the matte stays
  }
  cv::Mat out = hard.clone();
  out(roi).setTo(0);
  out(roi).setTo(255, (labels == cv::GC_FGD) | (labels == cv::GC_PR_FGD));
  if (cv::countNonZero(out) == 0) return hard;
  cv::Mat kept = character_pieces(out);
  if (!certain.empty()) kept |= pieces_touching(out, certain);
  return without_small_holes(kept, o.hole_fraction);
}

}  // namespace charanim
