#include "charanim/contour/curvature.hpp"

#include <algorithm>
#include <cmath>

#include "charanim/core/error.hpp"

namespace charanim {

Eigen::VectorXd turning_curvature(const Contour& contour, double window_px) {
  const Eigen::Index n = contour.rows();
  Eigen::VectorXd kappa = Eigen::VectorXd::Zero(n);
  if (n < 3) return kappa;
  CHARANIM_ASSERT(std::isfinite(window_px) && window_px >= 0);

  // Segment lengths; on an evenly spaced contour they all equal the spacing, but the real
  // lengths are summed so that slightly uneven sampling does not bias κ.
  Eigen::VectorXd seg(n);
  for (Eigen::Index i = 0; i < n; ++i) seg(i) = (contour.row((i + 1) % n) - contour.row(i)).norm();
  const double spacing = seg.sum() / static_cast<double>(n);
  if (!(spacing > 0)) return kappa;

  // w samples on each side, at most (n − 1) / 2 so that the two chords never overlap.
  Eigen::Index w = std::max<Eigen::Index>(1, std::lround(window_px / spacing));
  w = std::min<Eigen::Index>(w, std::max<Eigen::Index>(1, (n - 1) / 2));

  // Prefix sums of segment lengths for the arc length between any two samples.
  Eigen::VectorXd prefix(n + 1);
  prefix(0) = 0;
  for (Eigen::Index i = 0; i < n; ++i) prefix(i + 1) = prefix(i) + seg(i);
  const double total = prefix(n);
  auto arc = [&](Eigen::Index from, Eigen::Index count) {  // from sample `from`, `count` segments
    const Eigen::Index f = ((from % n) + n) % n;
    const Eigen::Index t = f + count;
    return t <= n ? prefix(t) - prefix(f) : (total - prefix(f)) + prefix(t - n);
  };

  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index prev = ((i - w) % n + n) % n;
    const Eigen::Index next = (i + w) % n;
    const Eigen::Vector2d u = (contour.row(i) - contour.row(prev)).transpose();
    const Eigen::Vector2d v = (contour.row(next) - contour.row(i)).transpose();
    // Turning angle between the chords, signed: > 0 when turning clockwise on screen (y down),
    // the same sense in which signed_area2() > 0.
    const double theta = std::atan2(u.x() * v.y() - u.y() * v.x(), u.dot(v));
    // κ = dθ/ds. Each chord's direction is (nearly) the tangent at the chord's middle, and the
    // two middles are half the arc p_{i−w} … p_{i+w} apart; so θ is divided by half that arc.
    const double half_arc = 0.5 * arc(prev, 2 * w);
    kappa(i) = half_arc > 0 ? theta / half_arc : 0.0;
  }
  return kappa;
}

}  // namespace charanim
