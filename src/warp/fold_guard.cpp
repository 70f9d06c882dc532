#include "charanim/warp/fold_guard.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "charanim/core/error.hpp"

namespace charanim {

GradientTerms displacement_gradient_terms(const cv::Mat& d, int x, int y) {
  const int y0 = std::max(0, y - 1), y1 = std::min(d.rows - 1, y + 1);
  const int x0 = std::max(0, x - 1), x1 = std::min(d.cols - 1, x + 1);
  const cv::Vec2f* row = d.ptr<cv::Vec2f>(y);
  const cv::Vec2f dx = (row[x1] - row[x0]) / std::max(1, x1 - x0);
  const cv::Vec2f dy = (d.ptr<cv::Vec2f>(y1)[x] - d.ptr<cv::Vec2f>(y0)[x]) / std::max(1, y1 - y0);
  return {static_cast<double>(dx[0]) + dy[1],
          static_cast<double>(dx[0]) * dy[1] - static_cast<double>(dx[1]) * dy[0]};
}

double fold_free_scale(const cv::Mat& d, const cv::Mat& inside, double margin) {
  CHARANIM_ASSERT(d.type() == CV_32FC2 && inside.type() == CV_8UC1 && inside.size() == d.size());
  CHARANIM_ASSERT(margin > 0 && margin <= 1);
  double limit = std::numeric_limits<double>::infinity();
  for (int y = 0; y < d.rows; ++y) {
    const std::uint8_t* in = inside.ptr<std::uint8_t>(y);
    for (int x = 0; x < d.cols; ++x) {
      if (!in[x]) continue;
      const GradientTerms g = displacement_gradient_terms(d, x, y);
      const double b = g.trace, a = g.det;
      // Smallest positive root of 1 + b u + a u² = 0.
      double root = std::numeric_limits<double>::infinity();
      if (std::abs(a) < 1e-12) {
        if (b < 0) root = -1.0 / b;
      } else {
        const double disc = b * b - 4 * a;
        if (disc >= 0) {
          const double s = std::sqrt(disc);
          for (double r : {(-b - s) / (2 * a), (-b + s) / (2 * a)})
            if (r > 0) root = std::min(root, r);
        }
      }
      limit = std::min(limit, root);
    }
  }
  if (limit > 1.0) return 1.0;  // no fold anywhere for u ≤ 1
  return margin * limit;
}

}  // namespace charanim
