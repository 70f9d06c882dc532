#pragma once
// The arbitrary-directional elliptic Gaussian (paper Eq. 1–2, with A_{θ,a} = S(a) R(θ)):
//   k(u) = exp(−‖S(a) R(θ) (u − v)‖² / (2σ²)),  S(a) = diag(1/a, a),
//   R(θ) = [cos θ  sin θ; −sin θ  cos θ].
// a = 1 is the circular Gaussian RBF. With a > 1 the kernel is long along the direction θ.

#include <cmath>

#include <Eigen/Core>

namespace charanim {

struct EllipticKernel {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // v
  double theta = 0.0;                                // orientation of the major axis, radians
  double sigma = 1.0;                                // scale, pixels (> 0)
  double aspect = 1.0;                               // a (> 0); 1 = circular

  // Squared Mahalanobis-like distance ‖S(a) R(θ) (u − v)‖² / σ².
  double distance2(const Eigen::Vector2d& u) const {
    const double c = std::cos(theta), s = std::sin(theta);
    const Eigen::Vector2d d = u - center;
    const double p = (c * d.x() + s * d.y()) / aspect;
    const double q = (-s * d.x() + c * d.y()) * aspect;
    return (p * p + q * q) / (sigma * sigma);
  }

  double operator()(const Eigen::Vector2d& u) const { return std::exp(-0.5 * distance2(u)); }
};

}  // namespace charanim
