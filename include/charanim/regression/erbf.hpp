#pragma once
// Displacement field of elliptic kernels plus an affine part (paper Eq. 3–5):
//   F(u) = Σ_i α_i k_i(u) + M u + ε,   α_i ∈ R²,
// with the kernels shared by the x and y displacements (one centre, shape and scale per kernel,
// a 2-vector weight): a kernel describes one moving piece of the character, and sharing halves
// the non-linear parameters, so the same anchors support twice as many pieces.
//
// fit_erbf() (paper §5.3, done better where the paper is vague):
//  1. the affine part by weighted least squares;
//  2. kernels added one at a time where the smoothed residual is largest, oriented along the
//     local anchor distribution (the contour direction, paper Fig. 5) and sized by the best of a
//     few candidate scales; after each addition all weights and the affine part are re-solved by
//     ridge-regularised linear least squares (Eq. 8, Cholesky — never an explicit inverse);
//     with `kernels = 0` the count is chosen here by residual analysis on held-out anchors;
//  3. joint refinement of centres, orientations, scales, aspects, weights and the affine part
//     by Levenberg–Marquardt (Ceres, analytic Jacobians; σ and a live as log σ, log a; optional
//     robust loss; per-anchor weights): the paper's joint refinement of all parameters (the
//     paper uses gradient descent on the same objective), `variable_projection = false`;
//  4. with circular_start, a second start: the refined circular fit, freed to be elliptic and
//     refined again; the lower cost wins, so an ERBF fit is never worse than the RBF fit
//     (elliptic_start = false keeps only this start);
//  5. with refine_anchors, steps 2–4 see an evenly spread subset of the anchors and the
//     weights and affine part are re-solved on all of them (the speed setting);
//  6. with variable_projection (default), step 3 moves only the kernel shapes and solves the
//     weights and the affine part exactly at every step (Golub–Pereyra, exact Jacobian): fewer
//     unknowns and better optima than the joint refinement, for ERBF and RBF fits alike.
// The circular RBF baseline (shape = circular) is the same fit with a ≡ 1 and θ unused, so every
// comparison is like for like.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "charanim/core/anchors.hpp"
#include "charanim/core/enum_names.hpp"
#include "charanim/regression/elliptic_kernel.hpp"

namespace charanim {

enum class KernelShape {
  elliptic,  // ERBF: arbitrary orientation and aspect (the paper's method)
  circular,  // RBF baseline: a = 1
};

enum class RobustLoss {
  none,    // plain least squares
  huber,   // quadratic below loss_scale px, linear above
  cauchy,  // log(1 + (r/loss_scale)²): strongly down-weights gross outliers
};

// The config's names; the report names a fit by its method instead (to_string: "erbf" | "rbf").
CHARANIM_ENUM_NAMES(KernelShape, {KernelShape::elliptic, "elliptic"},
                    {KernelShape::circular, "circular"});
CHARANIM_ENUM_NAMES(RobustLoss, {RobustLoss::none, "none"}, {RobustLoss::huber, "huber"},
                    {RobustLoss::cauchy, "cauchy"});

struct ErbfOptions {
  KernelShape shape = KernelShape::elliptic;  // elliptic = ERBF (the paper's), circular = RBF baseline
  int kernels = 18;             // number of kernels; 0 = choose by residual analysis
  double ridge = 1e-6;          // Tikhonov weight on α (Eq. 8 and the refinement), × Σ anchor weights
  int max_iterations = 30;      // Levenberg–Marquardt iterations (0 = no joint refinement)
  int refine_anchors = 0;       // place kernels and refine on at most this many anchors, evenly
                                // spread (0 = all); weights and affine part are then re-solved
                                // on all anchors
  bool circular_start = true;   // elliptic: also refine from the refined circular fit, keep the better
  bool elliptic_start = true;   // elliptic: refine from the elliptic placement (false: the
                                // circular start only — one start less, faster)
  bool variable_projection = true;  // refine the kernel shapes only, the weights and affine
                                // part solved exactly at every step (not with a robust loss,
                                // which is refined jointly); false = the paper's joint
                                // refinement of all parameters
  RobustLoss loss = RobustLoss::none;  // robust loss of the refinement
  double loss_scale = 2.0;      // px: residual size where the robust loss starts to bend
  std::optional<std::string> validate() const;
  // The speed settings (`--fast-fit`): the circular start only, placement and refinement on 300
  // evenly spread anchors, variable projection, at most 10 iterations per refinement.
  static ErbfOptions fast();
};

const char* to_string(KernelShape shape);  // "erbf" | "rbf"
const char* to_string(RobustLoss loss);    // "none" | "huber" | "cauchy"

struct FitSummary {
  std::string method;        // "erbf" or "rbf"
  int kernels = 0;
  bool converged = false;
  int iterations = 0;        // Levenberg–Marquardt iterations
  double initial_cost = 0;   // ½ Σ w ρ(‖r‖²) + ridge term, after the linear initialisation
  double final_cost = 0;     // after the joint refinement
  double rms_px = 0;         // √(Σ‖r‖² / n) over the anchors, unweighted
  std::string message;
};

class ErbfField {
 public:
  ErbfField() = default;  // the identity field (zero displacement)
  ErbfField(std::vector<EllipticKernel> kernels, Eigen::MatrixX2d weights, Eigen::Matrix2d linear,
            Eigen::Vector2d offset);

  // F(u) for one point and for n points (n × 2, vectorised over points).
  Eigen::Vector2d evaluate(const Eigen::Vector2d& u) const;
  Eigen::MatrixX2d evaluate(const Eigen::MatrixX2d& points) const;

  // ∂F/∂u at u (2 × 2, row = displacement component).
  Eigen::Matrix2d jacobian(const Eigen::Vector2d& u) const;

  // F on every pixel centre of an image of `size`, CV_32FC2 (dx, dy): exact on a lattice of
  // `step` pixels, bilinear in between, parallel over rows. step = 0 chooses the largest step
  // ≤ 8 whose guaranteed bound (interpolation_error_bound) is ≤ 0.02 px. The bound is
  // conservative (it adds up every kernel's worst curvature): the actual error is several
  // times smaller.
  cv::Mat displacement_on_grid(cv::Size size, int step = 4) const;

  // Exact F on every pixel (the reference for displacement_on_grid; slow).
  cv::Mat displacement_exact(cv::Size size) const;

  // A guaranteed bound on |bilinear − exact| per component at lattice step h:
  // h²/8 · (|F_xx| + |F_yy|)max ≤ h²/4 · Σ_i ‖α_i‖_∞ max(a_i, 1/a_i)² / σ_i² (the affine part
  // is reproduced exactly by bilinear interpolation).
  double interpolation_error_bound(int step) const;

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
// Error(nothing_to_animate) for unusable anchors (none, not finite, negative or all-zero
// weights). Few anchors are a regularised answer, never NaN: the kernel count is capped so that
// the parameters do not outnumber the residuals (said in summary->message), collinear anchors
// are handled by the pivoting / ridge-regularised solves.
ErbfField fit_erbf(const Anchors& anchors, const ErbfOptions& options = {},
                   FitSummary* summary = nullptr);

// rms of field(from) − (to − from) over the anchors.
double fit_rms(const ErbfField& field, const Anchors& anchors);

}  // namespace charanim
