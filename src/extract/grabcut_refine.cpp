#include "charanim/extract/grabcut_refine.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/image.hpp"
#include "charanim/core/options.hpp"
#include "charanim/extract/grabcut_solve.hpp"

namespace charanim {

std::optional<std::string> GrabCutRefineOptions::validate() const {
  return first_problem({check_range("grabcut.rect_iterations", rect_iterations, 1, 50),
                        check_range("grabcut.mask_iterations", mask_iterations, 1, 50),
                        check_range("grabcut.hole_fraction", hole_fraction, 0.0, 0.5),
                        check_range("grabcut.band", band, 0.0, 0.2),
                        check_range("grabcut.band_iterations", band_iterations, 1, 20)});
}

namespace {

// Erosion of the character regions before they become definite foreground, share of the long
// side (at least 1 px): a region's edge pixels may be mixed with the background.
constexpr double kInteriorErosion = 0.015;
// A coarse pass that kept under this share of the box is a speck, not trusted: the first pass runs.
constexpr double kMinCoarseShare = 0.05;

cv::Mat eroded(const cv::Mat& mask, int r) {
  cv::Mat out;
  cv::erode(mask, out, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)),
            cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

// cv::grabCut(bgr, mask, box, …, iterations, mode) for GC_INIT_WITH_RECT and GC_INIT_WITH_MASK,
// solved by grabcut_solve (the same labels, only the free pixels as nodes, the max-flow reused
// between iterations).
void run_grabcut(const cv::Mat& bgr, cv::Mat& mask, const cv::Rect& box, int iterations, int mode,
                 const GrabCutPairs* pairs, int start_step) {
  if (mode == cv::GC_INIT_WITH_RECT) {  // as cv::grabCut's initMaskWithRect
    mask.setTo(cv::GC_BGD);
    mask(box & cv::Rect(0, 0, bgr.cols, bgr.rows)).setTo(cv::GC_PR_FGD);
  }
  grabcut_solve(bgr, mask, iterations, pairs, start_step);
}

}  // namespace

// The connected pieces of `hard` that touch `certain` (what is the character for certain is
// kept with all of its piece, however small beside the largest).
cv::Mat pieces_touching(const cv::Mat& hard, const cv::Mat& certain) {
  cv::Mat cc;
  const int m = cv::connectedComponents(hard, cc, 8, CV_32S);
  std::vector<bool> touch(static_cast<std::size_t>(m), false);
  for (int y = 0; y < cc.rows; ++y) {
    const int* c = cc.ptr<int>(y);
    const std::uint8_t* k = certain.ptr<std::uint8_t>(y);
    for (int x = 0; x < cc.cols; ++x)
      if (k[x] && c[x] > 0) touch[static_cast<std::size_t>(c[x])] = true;
  }
  cv::Mat out = cv::Mat::zeros(hard.size(), CV_8U);
  for (int y = 0; y < cc.rows; ++y) {
    const int* c = cc.ptr<int>(y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < cc.cols; ++x)
      if (c[x] > 0 && touch[static_cast<std::size_t>(c[x])]) o[x] = 255;
  }
  return out;
}

cv::Mat character_pieces(const cv::Mat& hard, double piece_fraction, double piece_gap) {
  // One character, one silhouette: the largest connected piece, joined by every piece at least
  // `piece_fraction` of its area that lies within `piece_gap` (share of the long side) of what is
  // kept. A character whose colours GrabCut splits — a collar like the background, a head parted
  // from the body by a scarf — comes back whole; specks and far-off objects stay out.
  cv::Mat cc, stats, centroids;
  const int m = cv::connectedComponentsWithStats(hard, cc, stats, centroids, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int i = 1; i < m; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) > best_area) {
      best_area = stats.at<int>(i, cv::CC_STAT_AREA);
      best = i;
    }
  }
  if (best == 0) throw Error(ErrorCode::nothing_to_animate, "no character found: GrabCut kept nothing");
  cv::Mat kept = cc == best;
  if (piece_fraction <= 0 || piece_fraction >= 1) return kept;
  const int gap =
      std::max(1, static_cast<int>(std::lround(piece_gap * std::max(hard.cols, hard.rows))));
  std::vector<bool> taken(static_cast<std::size_t>(m), false);
  taken[static_cast<std::size_t>(best)] = true;
  // Grow until no piece joins: a piece may reach the character through another one.
  for (bool grew = true; grew;) {
    grew = false;
    const cv::Mat near = within_distance(kept, gap);
    for (int i = 1; i < m; ++i) {
      if (taken[static_cast<std::size_t>(i)] ||
          stats.at<int>(i, cv::CC_STAT_AREA) < piece_fraction * best_area)
        continue;
      const cv::Mat piece = cc == i;
      if (cv::countNonZero(piece & near) == 0) continue;
      kept |= piece;
      taken[static_cast<std::size_t>(i)] = true;
      grew = true;
    }
  }
  return kept;
}

cv::Mat without_small_holes(const cv::Mat& hard, double hole_fraction) {
  // A hole is a piece of background that does not reach the frame. An eye white like the sky,
  // a button like the wall, is part of the character; a gap between an arm and the body that is
  // a sizeable share of the character stays open.
  if (hole_fraction <= 0) return hard;
  cv::Mat cc, stats, centroids;
  const int m = cv::connectedComponentsWithStats(~hard, cc, stats, centroids, 4, CV_32S);
  const double limit = hole_fraction * cv::countNonZero(hard);
  cv::Mat out = hard.clone();
  for (int i = 1; i < m; ++i) {
    const int x = stats.at<int>(i, cv::CC_STAT_LEFT), y = stats.at<int>(i, cv::CC_STAT_TOP);
    const int w = stats.at<int>(i, cv::CC_STAT_WIDTH), h = stats.at<int>(i, cv::CC_STAT_HEIGHT);
    const bool touches_frame = x == 0 || y == 0 || x + w == hard.cols || y + h == hard.rows;
    if (!touches_frame && stats.at<int>(i, cv::CC_STAT_AREA) <= limit) out.setTo(255, cc == i);
  }
  return out;
}

namespace {

// The working box: `in.box` in the frame, with at least one pixel of frame outside it (GrabCut
// needs background samples).
cv::Rect working_box(const GrabCutInput& in) {
  const cv::Rect frame(0, 0, in.bgr.cols, in.bgr.rows);
  cv::Rect box = in.box & frame;
  if (box.width >= in.bgr.cols - 1 && box.height >= in.bgr.rows - 1) {
    box = cv::Rect(1, 1, in.bgr.cols - 2, in.bgr.rows - 2);
  }
  if (box.width < 2 || box.height < 2) {
    throw Error(ErrorCode::nothing_to_animate, "no character found: the character box is empty");
  }
  return box;
}

// The first pass's labels in `mask`: from the coarse character when it holds enough of the box,
// else GrabCut from the bare box.
void first_pass(const GrabCutInput& in, const cv::Rect& box, const GrabCutRefineOptions& o,
                cv::Mat& mask) {
  cv::Mat coarse;
  if (!in.coarse_fg.empty()) {
    CHARANIM_ASSERT(in.coarse_fg.type() == CV_8UC1);
    coarse = cv::Mat(in.bgr.size(), CV_8U, cv::Scalar(0));
    resize_mask(in.coarse_fg, in.bgr.size())(box).copyTo(coarse(box));
  }
  const int n_coarse = coarse.empty() ? 0 : cv::countNonZero(coarse);
  const bool from_coarse = n_coarse >= kMinCoarseShare * box.area() && n_coarse < box.area();
  if (from_coarse) {
    // The first pass was run at a smaller size: its character starts the constrained pass.
    mask(box).setTo(cv::GC_PR_BGD);
    mask.setTo(cv::GC_PR_FGD, coarse);
  } else {
    run_grabcut(in.bgr, mask, box, o.rect_iterations, cv::GC_INIT_WITH_RECT, in.pairs,
                in.start_step);
  }
}

// The constrained pass (paper §4): the region constraints replace the user's touch-up strokes —
// definite labels from the Chan–Vese regions, every other pixel keeps GrabCut's probable label.
void constrained_pass(const GrabCutInput& in, const cv::Rect& box, const GrabCutRefineOptions& o,
                      cv::Mat& mask) {
  const int r = std::max(1, static_cast<int>(std::lround(kInteriorErosion *
                                                         std::max(in.bgr.cols, in.bgr.rows))));
  const cv::Mat fg_now = (mask == cv::GC_FGD) | (mask == cv::GC_PR_FGD);
  // Only where the first pass agrees, so a wrongly chosen region does not force itself in.
  if (!in.sure_fg.empty()) mask.setTo(cv::GC_FGD, eroded(in.sure_fg, r) & fg_now);
  if (!in.sure_bg.empty()) mask.setTo(cv::GC_BGD, eroded(in.sure_bg, r));
  if (!in.certain_fg.empty()) mask.setTo(cv::GC_FGD, in.certain_fg);
  cv::Mat outside(in.bgr.size(), CV_8U, cv::Scalar(255));
  outside(box).setTo(0);
  mask.setTo(cv::GC_BGD, outside);
  const bool has_fg = cv::countNonZero((mask == cv::GC_FGD) | (mask == cv::GC_PR_FGD)) > 0;
  const bool has_bg = cv::countNonZero((mask == cv::GC_BGD) | (mask == cv::GC_PR_BGD)) > 0;
  if (has_fg && has_bg)
    run_grabcut(in.bgr, mask, box, o.mask_iterations, cv::GC_INIT_WITH_MASK, in.pairs,
                in.start_step);
}

}  // namespace

cv::Mat grabcut_refine(const GrabCutInput& in, const GrabCutRefineOptions& o) {
  ensure_valid(o);
  CHARANIM_ASSERT(in.bgr.type() == CV_8UC3);
  CHARANIM_ASSERT(!in.first_pass_only || in.coarse_fg.empty());
  const cv::Rect box = working_box(in);
  cv::Mat mask(in.bgr.size(), CV_8U, cv::Scalar(cv::GC_BGD));
  first_pass(in, box, o, mask);
  if (!in.first_pass_only) constrained_pass(in, box, o, mask);
  const cv::Mat hard = (mask == cv::GC_FGD) | (mask == cv::GC_PR_FGD);
  cv::Mat kept = character_pieces(hard);
  if (!in.certain_fg.empty()) kept |= pieces_touching(hard, in.certain_fg);
  return without_small_holes(kept, o.hole_fraction);
}

}  // namespace charanim
