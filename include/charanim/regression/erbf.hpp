#pragma once
// Displacement field of kernels plus an affine part (paper Eq. 3–5):
//   F(u) = Σ_i α_i k_i(u) + M u + ε,   α_i ∈ R²,
// with the kernels shared by the x and y displacements (one centre, shape and scale per kernel,
// a 2-vector weight), so that a kernel describes one moving piece of the character.
//
// FIRST FORM: fit_erbf() fits the affine part by weighted least squares, places kernels by
// farthest-point sampling from the anchor with the largest affine residual, gives them a
// circular shape and a common scale, and solves the weights by regularised linear least squares
// (Eq. 8). The joint non-linear refinement of centres, orientations, scales, aspects and weights
// (paper §5.3) and the choice of the kernel count by residual analysis are not done yet.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "charanim/core/anchors.hpp"
#include "charanim/regression/elliptic_kernel.hpp"

namespace charanim {

struct ErbfOptions {
  int kernels = 18;          // number of kernels (the paper settles near 18)
  double ridge = 1e-6;       // Tikhonov weight on α in Eq. 8, relative to the mean diagonal
  double sigma_scale = 1.0;  // kernel scale × the median spacing between kernel centres
  std::optional<std::string> validate() const;
};

struct FitSummary {
  std::string method;        // "erbf" or "rbf"
  int kernels = 0;
  bool converged = false;
  int iterations = 0;
  double initial_cost = 0;   // ½ Σ w‖r‖² before refinement
  double final_cost = 0;     // after
  double rms_px = 0;         // √(Σ‖r‖² / n) over the anchors, unweighted
  std::string message;
};

class ErbfField {
 public:
  ErbfField() = default;  // the identity field (zero displacement)
  ErbfField(std::vector<EllipticKernel> kernels, Eigen::MatrixX2d weights, Eigen::Matrix2d linear,
            Eigen::Vector2d offset);

  // F(u) for one point and for n points (n × 2).
  Eigen::Vector2d evaluate(const Eigen::Vector2d& u) const;
  Eigen::MatrixX2d evaluate(const Eigen::MatrixX2d& points) const;

  // F on every pixel centre of an image of `size`, CV_32FC2 (dx, dy). Exact on a lattice of
  // `step` pixels and bilinear in between; smooth fields lose well under 0.05 px at step 4.
  cv::Mat displacement_on_grid(cv::Size size, int step = 4) const;

  const std::vector<EllipticKernel>& kernels() const { return kernels_; }
  const Eigen::MatrixX2d& weights() const { return weights_; }  // m × 2, row i = α_i
  const Eigen::Matrix2d& linear() const { return linear_; }     // M
  const Eigen::Vector2d& offset() const { return offset_; }     // ε

 private:
  std::vector<EllipticKernel> kernels_;
  Eigen::MatrixX2d weights_ = Eigen::MatrixX2d(0, 2);
  Eigen::Matrix2d linear_ = Eigen::Matrix2d::Zero();
  Eigen::Vector2d offset_ = Eigen::Vector2d::Zero();
};

// Fits F to anchors.displacement() at anchors.from. Throws Error(usage) for bad options and
// Error(nothing_to_animate) for unusable anchors (none, or not finite).
ErbfField fit_erbf(const Anchors& anchors, const ErbfOptions& options = {},
                   FitSummary* summary = nullptr);

// rms of field(from) − (to − from) over the anchors.
double fit_rms(const ErbfField& field, const Anchors& anchors);

}  // namespace charanim
