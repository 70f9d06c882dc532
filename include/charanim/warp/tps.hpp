#pragma once
// Thin-plate spline displacement field (Bookstein 1989, "Principal warps"; smoothing spline
// after Wahba 1990) — a comparison deformer beside ERBF.
//
//   F(u) = a₀ + A u + Σ_i w_i U(‖u − p_i‖),   U(r) = r² log r,   w_i, a₀ ∈ R², A ∈ R^{2×2},
// with Σ w_i = 0 and Σ w_i p_iᵀ = 0 (the affine part is not bent). The coefficients solve
//   [K + λ C⁻¹   P] [w]   [d]
//   [Pᵀ          0] [a] = [0],   K_ij = U(‖p_i − p_j‖), P_i = (1, x_i, y_i), C = diag(c_i),
// d_i = q_i − p_i; this minimises Σ c_i ‖d_i − F(p_i)‖² + (λ / 8π) J(F), J the bending energy
// ∫∫ F_xx² + 2 F_xy² + F_yy² (ΔΔU = 8π δ). λ = 0 interpolates; the weights c_i matter only
// for λ > 0. Coordinates are scaled to unit extent and c_i to mean 1 first, so λ does not
// depend on the picture's size.
//
// Solve: the constraint Pᵀ w = 0 is eliminated with the QR factorisation of P (w = Q₂ γ,
// Q₂ spanning the complement of P's columns); Q₂ᵀ (K + λ C⁻¹) Q₂ is symmetric positive definite
// for distinct anchors (U is conditionally positive definite of order 2) and is factorised by
// Cholesky (Eigen LLT, LDLT with pivoting if that fails); the affine part follows from
// R a = Q₁ᵀ (d − (K + λ C⁻¹) w). No explicit inverse. Fewer than three non-collinear anchors
// leave part of the affine map undetermined: the minimum-norm solution keeps it at zero
// (translation only for one anchor, no gradient across the line for collinear ones).
//
// Duplicates: anchors closer than merge_distance are merged into one (weighted mean position
// and displacement, summed weight) — coincident anchors make K singular and conflicting targets
// cannot both be interpolated. Large n: the fit costs O(n³), so at most max_anchors anchors
// (evenly spaced in input order, which spreads them along each contour) are fitted; the summary
// message says so and the Deformer rms is over all anchors.

#include <optional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "charanim/core/anchors.hpp"

namespace charanim {

struct TpsOptions {
  double smoothing = 0.0;       // λ (see above): 0 = interpolate the anchors exactly
  double merge_distance = 0.5;  // px: merge anchors closer than this (0 = exact duplicates only)
  int max_anchors = 1500;       // fit at most this many anchors (the fit is O(n³))
  int step = 8;                 // px: lattice step of displacement_on_grid (1 = every pixel)
  std::optional<std::string> validate() const;
};

struct TpsSummary {
  Eigen::Index anchors = 0;  // anchors given (weight > 0)
  Eigen::Index centres = 0;  // anchors fitted after merging and subsampling
  Eigen::Index merged = 0;   // anchors merged into a neighbour
  bool cholesky = true;      // false: LLT failed and LDLT was used
  std::string message;
};

class TpsField {
 public:
  TpsField() = default;  // the identity field

  // F(u) at n points (n × 2), blocks of points against all centres (vectorised log).
  Eigen::MatrixX2d evaluate(const Eigen::MatrixX2d& points) const;
  Eigen::Vector2d evaluate(const Eigen::Vector2d& point) const;

  // F on every pixel centre of `size`, CV_32FC2 (dx, dy): exact on a lattice of `step` px,
  // bilinear in between; step = 0 uses the fit's TpsOptions::step.
  cv::Mat displacement_on_grid(cv::Size size, int step = 0) const;

  Eigen::Index centres() const { return centres_.rows(); }

 private:
  friend TpsField fit_tps(const Anchors&, const TpsOptions&, TpsSummary*);
  int step_ = 8;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  // coordinates are (u − origin) / scale
  double scale_ = 1;
  Eigen::MatrixX2d centres_ = Eigen::MatrixX2d(0, 2);                         // p_i, normalised
  Eigen::MatrixX2d w_ = Eigen::MatrixX2d(0, 2);                               // w_i (px)
  Eigen::Matrix<double, 3, 2> affine_ = Eigen::Matrix<double, 3, 2>::Zero();  // rows a₀, A ᵀ (px)
};

// Fits F to anchors.displacement() at anchors.from (anchors with weight 0 ignored). Throws
// Error(usage) for bad options and Error(nothing_to_animate) when no anchor has weight > 0.
TpsField fit_tps(const Anchors& anchors, const TpsOptions& options = {},
                 TpsSummary* summary = nullptr);

}  // namespace charanim
