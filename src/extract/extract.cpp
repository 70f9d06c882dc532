#include "charanim/extract/extract.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/core/random.hpp"

namespace charanim {

std::optional<std::string> ExtractOptions::validate() const {
  return first_problem({check_range("working_size", working_size, 64, 4096),
                        check_range("grabcut_iterations", grabcut_iterations, 1, 50),
                        check_range("border_band", border_band, 0.001, 0.25),
                        check_range("unlike_distance", unlike_distance, 1.0, 200.0),
                        check_range("border_clusters", border_clusters, 1, 32),
                        check_range("min_area_fraction", min_area_fraction, 0.0, 0.5)});
}

namespace {

cv::Rect bounding_box(const cv::Mat& alpha) {
  cv::Mat inside = alpha >= 128;
  std::vector<cv::Point> points;
  cv::findNonZero(inside, points);
  return points.empty() ? cv::Rect() : cv::boundingRect(points);
}

Matte from_alpha(const Image& image) {
  Matte m;
  m.alpha = image.alpha.clone();
  m.box = bounding_box(m.alpha);
  m.source = "alpha-channel";
  return m;
}

// Foreground candidates: pixels whose Lab colour is far from every cluster of border colours.
cv::Mat unlike_border(const cv::Mat& lab, const ExtractOptions& o) {
  const int band = std::max(2, static_cast<int>(std::lround(o.border_band * std::min(lab.cols, lab.rows))));
  cv::Mat border_mask(lab.size(), CV_8U, cv::Scalar(255));
  border_mask(cv::Rect(band, band, std::max(0, lab.cols - 2 * band), std::max(0, lab.rows - 2 * band)))
      .setTo(0);
  std::vector<cv::Vec3f> samples;
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x)
      if (border_mask.at<std::uint8_t>(y, x)) samples.push_back(lab.at<cv::Vec3f>(y, x));
  const int k = std::min<int>(o.border_clusters, static_cast<int>(samples.size()));
  cv::Mat labels, centres;
  cv::kmeans(cv::Mat(samples).reshape(1), k, labels,
             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.5), 2,
             cv::KMEANS_PP_CENTERS, centres);
  cv::Mat fg(lab.size(), CV_8U);
  const float limit2 = static_cast<float>(o.unlike_distance * o.unlike_distance);
  for (int y = 0; y < lab.rows; ++y) {
    for (int x = 0; x < lab.cols; ++x) {
      const cv::Vec3f p = lab.at<cv::Vec3f>(y, x);
      float best = 1e30f;
      for (int c = 0; c < centres.rows; ++c) {
        const float* q = centres.ptr<float>(c);
        const float d = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                        (p[2] - q[2]) * (p[2] - q[2]);
        best = std::min(best, d);
      }
      fg.at<std::uint8_t>(y, x) = best > limit2 ? 255 : 0;
    }
  }
  return fg;
}

}  // namespace

Matte extract_character(const Image& image, const ExtractOptions& options) {
  ensure_valid(options);
  CHARANIM_ASSERT(!image.bgr.empty());
  if (image.has_alpha() && !is_constant(image.alpha, 255)) {
    if (is_constant(image.alpha, 0)) {
      throw Error(ErrorCode::nothing_to_animate, "the picture is fully transparent");
    }
    Matte m = from_alpha(image);
    if (m.box.area() == 0) {
      throw Error(ErrorCode::nothing_to_animate, "no pixel of the picture is half opaque");
    }
    return m;
  }
  if (image.width() < 8 || image.height() < 8) {
    throw Error(ErrorCode::nothing_to_animate, "the picture is too small to hold a character");
  }

  SeededRng rng(options.seed);
  // Work on a reduced copy; GrabCut's cost grows with the pixel count.
  const double scale =
      std::min(1.0, static_cast<double>(options.working_size) / std::max(image.width(), image.height()));
  cv::Mat small;
  cv::resize(image.bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::Mat lab;
  small.convertTo(lab, CV_32F, 1.0 / 255.0);
  cv::cvtColor(lab, lab, cv::COLOR_BGR2Lab);

  cv::Mat fg = unlike_border(lab, options);
  cv::morphologyEx(fg, fg, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  const double min_area = options.min_area_fraction * small.total();
  cv::Rect box;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < min_area) continue;
    const cv::Rect r(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                     stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    box = box.area() == 0 ? r : (box | r);
  }
  if (box.area() == 0) {
    throw Error(ErrorCode::nothing_to_animate,
                "no character found: nothing in the picture stands out from its border");
  }
  // GrabCut needs some background inside the picture around the box.
  const int pad = std::max(2, static_cast<int>(0.02 * std::max(small.cols, small.rows)));
  box = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) &
        cv::Rect(0, 0, small.cols, small.rows);
  if (box.width >= small.cols - 1 && box.height >= small.rows - 1) {
    box = cv::Rect(1, 1, small.cols - 2, small.rows - 2);
  }

  cv::Mat gc_mask(small.size(), CV_8U, cv::Scalar(cv::GC_BGD));
  cv::Mat bgd_model, fgd_model;
  try {
    cv::grabCut(small, gc_mask, box, bgd_model, fgd_model, options.grabcut_iterations,
                cv::GC_INIT_WITH_RECT);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::nothing_to_animate, std::string("no character found: GrabCut failed (") +
                                                   e.err + ")");
  }
  cv::Mat hard = (gc_mask == cv::GC_FGD) | (gc_mask == cv::GC_PR_FGD);
  // Keep the largest connected piece and fill its holes: one character, one silhouette.
  cv::Mat cc_labels, cc_stats, cc_centroids;
  const int m = cv::connectedComponentsWithStats(hard, cc_labels, cc_stats, cc_centroids, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int i = 1; i < m; ++i) {
    if (cc_stats.at<int>(i, cv::CC_STAT_AREA) > best_area) {
      best_area = cc_stats.at<int>(i, cv::CC_STAT_AREA);
      best = i;
    }
  }
  if (best == 0) throw Error(ErrorCode::nothing_to_animate, "no character found: GrabCut kept nothing");
  hard = cc_labels == best;

  Matte matte;
  cv::Mat soft;
  hard.convertTo(soft, CV_32F, 1.0 / 255.0);
  cv::resize(soft, soft, image.size(), 0, 0, cv::INTER_LINEAR);
  const int blur = std::max(1, static_cast<int>(std::lround(0.5 / scale))) | 1;
  cv::GaussianBlur(soft, soft, cv::Size(blur, blur), 0);
  soft.convertTo(matte.alpha, CV_8U, 255.0);
  matte.box = bounding_box(matte.alpha);
  matte.source = "grabcut-auto-box";
  if (matte.box.area() == 0) throw Error(ErrorCode::nothing_to_animate, "no character found");
  return matte;
}

}  // namespace charanim
