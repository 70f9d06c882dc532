#include "charanim/warp/fold_guard.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {
namespace {

// Smoothing σ of the first local pass, pixels (doubled every two passes): about the width of
// the crease between two anchors pulled across each other.
constexpr double kFirstSigmaPx = 3;
// The global damping stops this far short of the largest fold-free scale.
constexpr double kDampingMargin = 0.8;

}  // namespace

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

cv::Mat worst_jacobian(const cv::Mat& d) {
  CHARANIM_ASSERT(d.type() == CV_32FC2);
  cv::Mat out(d.size(), CV_32FC1);
  cv::parallel_for_(cv::Range(0, d.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* o = out.ptr<float>(y);
      for (int x = 0; x < d.cols; ++x) {
        const GradientTerms g = displacement_gradient_terms(d, x, y);
        // f(u) = 1 + b u + a u², f(0) = 1: its minimum on [0, 1] is at u = 1 or at the vertex.
        const double b = g.trace, a = g.det;
        double worst = std::min(1.0, 1 + b + a);
        if (a > 0) {
          const double u = -b / (2 * a);
          if (u > 0 && u < 1) worst = std::min(worst, 1 + b * u + a * u * u);
        }
        o[x] = static_cast<float>(worst);
      }
    }
  });
  return out;
}

namespace {

double min_inside(const cv::Mat& values, const cv::Mat& inside) {
  double lo = 1;
  if (cv::countNonZero(inside) > 0) cv::minMaxLoc(values, &lo, nullptr, nullptr, nullptr, inside);
  return lo;
}

// `r` pixels more on every side of `box`, clipped to the picture; empty for an empty box.
cv::Rect grown_box(const cv::Rect& box, int r, cv::Size size) {
  if (box.empty()) return {};
  return cv::Rect(box.x - r, box.y - r, box.width + 2 * r, box.height + 2 * r) &
         cv::Rect(0, 0, size.width, size.height);
}

// `mask` dilated by OpenCV's elliptic element of radius r, over the box of its non-zero pixels
// grown by r only (the same pixels as over the whole picture, at the cost of that box).
void dilate_near(cv::Mat& mask, int r) {
  const cv::Rect near = grown_box(cv::boundingRect(mask), r, mask.size());
  if (near.empty()) return;
  cv::Mat part = mask(near);
  cv::dilate(part, part, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}),
             cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
}

}  // namespace

std::optional<std::string> FoldRepairOptions::validate() const {
  return first_problem({check_range("folds.min_jacobian", min_jacobian, 0.0, 0.9),
                        check_range("folds.passes", passes, 0, 50)});
}

FoldRepair repair_folds(cv::Mat& d, const cv::Mat& inside, const FoldRepairOptions& options) {
  CHARANIM_ASSERT(d.type() == CV_32FC2 && inside.type() == CV_8UC1 && inside.size() == d.size());
  ensure_valid(options);
  FoldRepair result;
  cv::Mat counted = inside != 0;
  cv::Mat jac = worst_jacobian(d);
  result.worst_before = min_inside(jac, counted);
  cv::Mat changed = cv::Mat::zeros(d.size(), CV_8UC1);
  double sigma = kFirstSigmaPx;
  for (int pass = 0; pass < options.passes; ++pass) {
    cv::Mat bad = (jac < options.min_jacobian) & counted;
    if (cv::countNonZero(bad) == 0) break;
    ++result.passes;
    // Grow the bad set by 2σ, feather it by σ: the weight of the smoothed field.
    const int grow = static_cast<int>(std::ceil(2 * sigma));
    dilate_near(bad, grow);
    changed |= bad;
    const cv::Rect roi = cv::boundingRect(bad);
    const int pad = static_cast<int>(std::ceil(4 * sigma));
    const cv::Rect work =
        cv::Rect(roi.x - pad, roi.y - pad, roi.width + 2 * pad, roi.height + 2 * pad) &
        cv::Rect(0, 0, d.cols, d.rows);
    cv::Mat weight;
    bad(work).convertTo(weight, CV_32F, 1.0 / 255);
    cv::GaussianBlur(weight, weight, cv::Size(), sigma);
    cv::Mat smooth;
    cv::GaussianBlur(d(work), smooth, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
    cv::Mat region = d(work);
    for (int y = 0; y < work.height; ++y) {
      const float* w = weight.ptr<float>(y);
      const cv::Vec2f* s = smooth.ptr<cv::Vec2f>(y);
      cv::Vec2f* o = region.ptr<cv::Vec2f>(y);
      for (int x = 0; x < work.width; ++x) o[x] = w[x] * s[x] + (1 - w[x]) * o[x];
    }
    jac = worst_jacobian(d);
    if (pass % 2 == 1) sigma *= 2;
  }
  const int n_inside = cv::countNonZero(counted);
  result.repaired_fraction = n_inside ? cv::countNonZero(changed & counted) / double(n_inside) : 0;
  if (min_inside(jac, counted) <= 0) {
    result.damping = fold_free_scale(d, counted, kDampingMargin);
    d *= result.damping;
    jac = worst_jacobian(d);
  }
  result.worst_after = min_inside(jac, counted);
  return result;
}

}  // namespace charanim
