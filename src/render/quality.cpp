#include "charanim/render/quality.hpp"

#include <algorithm>
#include <vector>

#include "charanim/core/error.hpp"
#include "charanim/warp/fold_guard.hpp"

namespace charanim {

namespace {
double luma_straight(const cv::Vec4b& p) {
  if (p[3] == 0) return 0;
  const double s = 255.0 / p[3];
  return s * (0.114 * p[0] + 0.587 * p[1] + 0.299 * p[2]);
}
}  // namespace

double layer_ghosting(const cv::Mat& a, const cv::Mat& b) {
  CHARANIM_ASSERT(a.type() == CV_8UC4 && b.type() == CV_8UC4 && a.size() == b.size());
  double sum = 0;
  std::int64_t count = 0;
  for (int y = 0; y < a.rows; ++y) {
    const cv::Vec4b* pa = a.ptr<cv::Vec4b>(y);
    const cv::Vec4b* pb = b.ptr<cv::Vec4b>(y);
    for (int x = 0; x < a.cols; ++x) {
      if (pa[x][3] >= 128 && pb[x][3] >= 128) {
        sum += std::abs(std::min(255.0, luma_straight(pa[x])) - std::min(255.0, luma_straight(pb[x])));
        ++count;
      }
    }
  }
  return count ? sum / static_cast<double>(count) : -1.0;
}

double foldover_fraction(const cv::Mat& d, const cv::Mat& inside, std::span<const double> times) {
  CHARANIM_ASSERT(d.type() == CV_32FC2 && inside.type() == CV_8UC1 && inside.size() == d.size());
  std::int64_t total = 0, folded = 0;
  for (int y = 0; y < d.rows; ++y) {
    const std::uint8_t* in = inside.ptr<std::uint8_t>(y);
    for (int x = 0; x < d.cols; ++x) {
      if (!in[x]) continue;
      ++total;
      // J(t) = I + t ∇D, det J = 1 + t tr∇D + t² det∇D.
      const GradientTerms g = displacement_gradient_terms(d, x, y);
      const double tr = g.trace, det = g.det;
      for (double t : times) {
        if (1 + t * tr + t * t * det <= 0) {
          ++folded;
          break;
        }
      }
    }
  }
  return total ? static_cast<double>(folded) / static_cast<double>(total) : 0.0;
}

double temporal_jump(std::span<const double> diffs) {
  if (diffs.empty()) return 0;
  std::vector<double> sorted(diffs.begin(), diffs.end());
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double largest = sorted.back();
  return median > 0 ? largest / median : (largest > 0 ? largest : 1.0);
}

double mean_abs_difference(const cv::Mat& a, const cv::Mat& b) {
  CHARANIM_ASSERT(a.size() == b.size() && a.type() == b.type());
  return cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total() * a.channels());
}

}  // namespace charanim
