#include "charanim/extract/soft_alpha.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edge_filter.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/image.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> SoftAlphaOptions::validate() const {
  return check_range("soft_alpha.eps", eps, 1e-8, 1.0);
}

cv::Mat soft_alpha(const cv::Mat& hard, const cv::Mat& guide, double upsampling,
                   const SoftAlphaOptions& o) {
  ensure_valid(o);
  CHARANIM_ASSERT(hard.type() == CV_8U && guide.type() == CV_8UC3 && hard.size() == guide.size());
  // The radius covers one and a half upsampled pixels (at least 2 px): enough to move a coarse
  // boundary onto the picture's edge; the band is twice that.
  const int radius = std::max(2, static_cast<int>(std::lround(1.5 * upsampling)));
  const int band = 2 * radius;
  // Only the band around the boundary is filtered: crop to its bounding box (plus the radius).
  // Both labels within the elliptic element of radius `band`.
  const cv::Mat edge_band = near_both_labels(hard, band);
  cv::Mat out = hard.clone();
  std::vector<cv::Point> pts;
  cv::findNonZero(edge_band, pts);
  if (pts.empty()) return out;
  cv::Rect roi = cv::boundingRect(pts);
  roi = cv::Rect(roi.x - radius, roi.y - radius, roi.width + 2 * radius, roi.height + 2 * radius) &
        cv::Rect(0, 0, hard.cols, hard.rows);
  cv::Mat g, src, filtered;
  guide(roi).convertTo(g, CV_32F, 1.0 / 255.0);
  hard(roi).convertTo(src, CV_32F, 1.0 / 255.0);
  cv::ximgproc::guidedFilter(g, src, filtered, radius, o.eps);
  cv::Mat soft;
  filtered.convertTo(soft, CV_8U, 255.0);  // saturates to [0, 255]
  soft.copyTo(out(roi), edge_band(roi));
  return out;
}

}  // namespace charanim
