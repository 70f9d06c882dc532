#include "charanim/correspond/silhouette_match.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> SilhouetteMatchOptions::validate() const {
  return first_problem({check_range("spacing", spacing, 0.5, 100.0),
                        check_range("min_samples", min_samples, 8, 100000),
                        check_range("max_samples", max_samples, min_samples, 100000),
                        check_range("smoothing_radius", smoothing_radius, 0, 50),
                        check_range("ring_distance", ring_distance, 0.0, 2.0),
                        check_range("ring_spacing", ring_spacing, 1.0, 1000.0),
                        check_range("ring_weight", ring_weight, 0.0, 100.0)});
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

namespace {

// Traces, smooths and resamples a silhouette so that it runs clockwise on screen.
Contour silhouette_samples(const cv::Mat& alpha, int count, int smoothing) {
  Contour c = smooth_closed(trace_outer_contour(alpha), smoothing);
  if (c.rows() == 0) return c;
  if (signed_area2(c) < 0) c = c.colwise().reverse().eval();
  return resample_closed(c, count);
}

}  // namespace

Anchors match_silhouettes(const KeyPoses& poses, const SilhouetteMatchOptions& options) {
  ensure_valid(options);
  const Contour traced = trace_outer_contour(poses.a.alpha);
  if (traced.rows() < 3) {
    throw Error(ErrorCode::nothing_to_animate, "the character's silhouette is too small to move");
  }
  const int count = std::clamp(static_cast<int>(perimeter(traced) / options.spacing),
                               options.min_samples, options.max_samples);
  const Contour a = silhouette_samples(poses.a.alpha, count, options.smoothing_radius);
  const Contour b = silhouette_samples(poses.b.alpha, count, options.smoothing_radius);
  if (b.rows() != a.rows()) {
    throw Error(ErrorCode::nothing_to_animate, "the second key pose has no silhouette");
  }
  const int shift = best_cyclic_shift(a, b);

  Anchors anchors;
  anchors.from = a;
  anchors.to.resize(count, 2);
  for (int i = 0; i < count; ++i) anchors.to.row(i) = b.row((i + shift) % count);
  anchors.weight = Eigen::VectorXd::Ones(count);

  // Identity ring: the union of both silhouettes, grown by a margin, stays where it is.
  const int margin = std::max(
      3, static_cast<int>(std::lround(options.ring_distance *
                                      std::max(poses.part.width, poses.part.height))));
  cv::Mat both = cv::max(poses.a.alpha, poses.b.alpha) >= 128;
  cv::Mat padded;
  cv::copyMakeBorder(both, padded, margin + 1, margin + 1, margin + 1, margin + 1,
                     cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::dilate(padded, padded,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * margin + 1, 2 * margin + 1}));
  Contour ring = trace_outer_contour(padded);
  if (ring.rows() >= 3) {
    const int ring_count = std::max(16, static_cast<int>(perimeter(ring) / options.ring_spacing));
    ring = resample_closed(ring, ring_count);
    ring.array() -= margin + 1;
    Anchors still{ring, ring, Eigen::VectorXd::Constant(ring_count, options.ring_weight)};
    anchors.append(still);
  }
  return anchors;
}

}  // namespace charanim
