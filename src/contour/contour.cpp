#include "charanim/contour/contour.hpp"

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

Contour trace_outer_contour(const cv::Mat& mask, int threshold) {
  CHARANIM_ASSERT(mask.type() == CV_8UC1);
  cv::Mat binary = mask >= threshold;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(binary, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::size_t best = contours.size();
  double best_area = -1;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    const double a = std::abs(cv::contourArea(contours[i]));
    if (a > best_area) {
      best_area = a;
      best = i;
    }
  }
  if (best == contours.size()) return Contour(0, 2);
  const auto& c = contours[best];
  Contour out(static_cast<Eigen::Index>(c.size()), 2);
  for (std::size_t i = 0; i < c.size(); ++i) {
    out(static_cast<Eigen::Index>(i), 0) = c[i].x;
    out(static_cast<Eigen::Index>(i), 1) = c[i].y;
  }
  return out;
}

cv::Mat filled_silhouette(const cv::Mat& mask, int threshold) {
  CHARANIM_ASSERT(mask.type() == CV_8UC1);
  std::vector<std::vector<cv::Point>> outlines;
  cv::findContours(mask >= threshold, outlines, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat filled = cv::Mat::zeros(mask.size(), CV_8U);
  cv::drawContours(filled, outlines, -1, cv::Scalar(255), cv::FILLED);
  return filled;
}

double perimeter(const Contour& c) {
  double total = 0;
  const Eigen::Index n = c.rows();
  for (Eigen::Index i = 0; i < n; ++i) total += (c.row((i + 1) % n) - c.row(i)).norm();
  return total;
}

double signed_area2(const Contour& c) {
  double s = 0;
  const Eigen::Index n = c.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index j = (i + 1) % n;
    s += c(i, 0) * c(j, 1) - c(j, 0) * c(i, 1);
  }
  return s;
}

Contour resample_closed(const Contour& c, int count) {
  CHARANIM_ASSERT(count > 0);
  const Eigen::Index n = c.rows();
  if (n == 0) return Contour(0, 2);
  Contour out(count, 2);
  const double total = perimeter(c);
  if (n == 1 || total <= 0) {
    for (int k = 0; k < count; ++k) out.row(k) = c.row(0);
    return out;
  }
  const double step = total / count;
  Eigen::Index seg = 0;
  double seg_start = 0;  // arc length at the start of segment `seg`
  double seg_len = (c.row(1 % n) - c.row(0)).norm();
  for (int k = 0; k < count; ++k) {
    const double s = k * step;
    while (seg_start + seg_len < s && seg < n - 1) {
      seg_start += seg_len;
      ++seg;
      seg_len = (c.row((seg + 1) % n) - c.row(seg)).norm();
    }
    const double u = seg_len > 0 ? std::clamp((s - seg_start) / seg_len, 0.0, 1.0) : 0.0;
    out.row(k) = (1 - u) * c.row(seg) + u * c.row((seg + 1) % n);
  }
  return out;
}

Contour smooth_closed(const Contour& c, int radius) {
  const Eigen::Index n = c.rows();
  if (radius <= 0 || n < 3) return c;
  Contour out(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::RowVector2d sum = Eigen::RowVector2d::Zero();
    for (int d = -radius; d <= radius; ++d) sum += c.row(((i + d) % n + n) % n);
    out.row(i) = sum / (2.0 * radius + 1);
  }
  return out;
}

int best_cyclic_shift(const Contour& a, const Contour& b) {
  CHARANIM_ASSERT(a.rows() == b.rows());
  const Eigen::Index n = a.rows();
  int best = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  for (Eigen::Index s = 0; s < n; ++s) {
    double cost = 0;
    for (Eigen::Index i = 0; i < n && cost < best_cost; ++i) {
      cost += (a.row(i) - b.row((i + s) % n)).squaredNorm();
    }
    if (cost < best_cost) {
      best_cost = cost;
      best = static_cast<int>(s);
    }
  }
  return best;
}

}  // namespace charanim
