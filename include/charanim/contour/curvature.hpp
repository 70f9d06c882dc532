#pragma once
// Curvature along a closed contour sampled at even arc length (paper §5.2: feature blocks are
// chosen by "the curvature of the region boundary").

#include <Eigen/Core>

#include "charanim/contour/contour.hpp"

namespace charanim {

// Signed curvature κ_i (1/pixels) at every sample of a closed, evenly spaced contour: the
// turning angle between the chords p_{i−w} → p_i and p_i → p_{i+w}, divided by half the arc
// length between p_{i−w} and p_{i+w} (the distance between the chords' middles, where their
// directions are the tangent; dividing by the whole arc would give 1/(2r) on a circle), with
// w = max(1, round(window_px / spacing)), at most (n − 1) / 2. So a circle of radius r gives
// |κ| ≈ 1/r whatever the sampling (scale-aware). The sign is positive where the contour turns
// clockwise on screen (convex parts of a clockwise contour, signed_area2() > 0). Contours of
// fewer than 3 points give zeros.
Eigen::VectorXd turning_curvature(const Contour& contour, double window_px);

}  // namespace charanim
