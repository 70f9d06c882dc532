// fit_erbf(): affine least squares, greedy residual-driven kernel placement with ridge linear
// least squares (Eq. 8), model order by held-out residual, and joint Levenberg–Marquardt
// refinement with Ceres (paper §5.3). See erbf.hpp for the outline.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <sstream>

#include <ceres/ceres.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/regression/erbf.hpp"
#include "charanim/regression/erbf_cost.hpp"

namespace charanim {
namespace {

// kernels = 0: at most this many kernels, added while each lowers the held-out rms by at least
// kMinGain (a smaller gain is noise), and no more once the rms is below kTargetRmsPx (invisible).
constexpr int kMaxKernels = 40;
constexpr double kMinGain = 0.03;
constexpr double kTargetRmsPx = 0.1;
// σ within [kMinSigma, kMaxSigma] × the anchors' extent: narrower kernels make a rough field,
// wider ones only repeat the affine part.
constexpr double kMinSigma = 0.02;
constexpr double kMaxSigma = 2.0;
// Largest a (and smallest 1/a) of an elliptic kernel: a longer kernel is a crease, not a piece.
constexpr double kMaxAspect = 8.0;

// The anchors in normalised units: u' = (u − centre) / scale, d' = d / scale, with scale the
// larger side of the anchors' bounding box, so that options in "× extent" units mean the same
// on every picture and the solves are well conditioned.
struct Data {
  Eigen::MatrixX2d u;
  Eigen::MatrixX2d d;
  Eigen::VectorXd w;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double scale = 1;
  Eigen::Vector2d lo, hi;  // bounding box of u
};

Data normalise(const Anchors& anchors) {
  Data data;
  const Eigen::Vector2d lo = anchors.from.colwise().minCoeff().transpose();
  const Eigen::Vector2d hi = anchors.from.colwise().maxCoeff().transpose();
  data.centre = 0.5 * (lo + hi);
  const double extent = (hi - lo).maxCoeff();
  data.scale = extent > 1e-9 ? extent : 1.0;
  data.u = (anchors.from.rowwise() - data.centre.transpose()) / data.scale;
  data.d = anchors.displacement() / data.scale;
  data.w = anchors.weight;
  data.lo = (lo - data.centre) / data.scale;
  data.hi = (hi - data.centre) / data.scale;
  return data;
}

// k(u_j) for all anchors (vectorised).
Eigen::VectorXd kernel_column(const Eigen::MatrixX2d& u, const EllipticKernel& k) {
  const double c = std::cos(k.theta), s = std::sin(k.theta);
  const Eigen::ArrayXd dx = u.col(0).array() - k.center.x();
  const Eigen::ArrayXd dy = u.col(1).array() - k.center.y();
  const Eigen::ArrayXd p = (c * dx + s * dy) / (k.aspect * k.sigma);
  const Eigen::ArrayXd q = (-s * dx + c * dy) * (k.aspect / k.sigma);
  return (-0.5 * (p * p + q * q)).exp().matrix();
}

Eigen::MatrixXd kernel_matrix(const Eigen::MatrixX2d& u, const std::vector<EllipticKernel>& ks) {
  Eigen::MatrixXd k(u.rows(), static_cast<Eigen::Index>(ks.size()));
  for (std::size_t i = 0; i < ks.size(); ++i) k.col(static_cast<Eigen::Index>(i)) = kernel_column(u, ks[i]);
  return k;
}

struct LinearFit {
  Eigen::MatrixX2d alpha;  // m × 2
  Eigen::Matrix<double, 3, 2> affine;  // rows: M column x, M column y, ε  (d ≈ [x y 1] β)
  Eigen::MatrixX2d residual;  // d − F(u), n × 2
};

// Weights and affine part for fixed kernels: the ridge-regularised weighted least squares of
// Eq. 8 with the affine part solved jointly, min Σ_j w_j ‖Φ_j β − d_j‖² + λ Σ_i ‖α_i‖²,
// through the normal equations (Φᵀ W Φ + Λ) β = Φᵀ W d and an LDLᵀ (Cholesky) factorisation.
// A tiny ridge on the affine block keeps the system definite for collinear anchors; if the
// factorisation still fails, column-pivoting QR of the stacked system gives the basic solution.
// Φ = [K | u 1] (n × (m + 3)), the design matrix of Eq. 8: the kernel columns, then the affine
// part (d ≈ Φ β).
Eigen::MatrixXd design_matrix(const Eigen::MatrixX2d& u, const Eigen::MatrixXd& k) {
  const Eigen::Index m = k.cols();
  Eigen::MatrixXd phi(u.rows(), m + 3);
  phi.leftCols(m) = k;
  phi.col(m) = u.col(0);
  phi.col(m + 1) = u.col(1);
  phi.col(m + 2).setOnes();
  return phi;
}

// The ridge of Eq. 8 on the normal matrix of Φ: λ on the m kernel weights, and a tiny ridge on
// every unknown that keeps the system definite for collinear anchors.
void add_ridge(Eigen::MatrixXd& normal, Eigen::Index m, double lambda) {
  const double tiny = 1e-12 * std::max(1e-300, normal.diagonal().maxCoeff());
  normal.diagonal().head(m).array() += lambda + tiny;
  normal.diagonal().tail(3).array() += tiny;
}

LinearFit solve_linear(const Data& data, const Eigen::MatrixXd& k, const Eigen::VectorXd& w,
                       double lambda) {
  const Eigen::Index n = data.u.rows(), m = k.cols();
  const Eigen::MatrixXd phi = design_matrix(data.u, k);
  const Eigen::MatrixXd wphi = w.asDiagonal() * phi;
  Eigen::MatrixXd normal = phi.transpose() * wphi;
  const Eigen::MatrixXd rhs = wphi.transpose() * data.d;
  add_ridge(normal, m, lambda);
  Eigen::MatrixXd beta = normal.ldlt().solve(rhs);
  if (!beta.allFinite()) {
    Eigen::MatrixXd stacked = Eigen::MatrixXd::Zero(n + m, m + 3);
    Eigen::MatrixXd target = Eigen::MatrixXd::Zero(n + m, 2);
    const Eigen::VectorXd sw = w.cwiseSqrt();
    stacked.topRows(n) = sw.asDiagonal() * phi;
    target.topRows(n) = sw.asDiagonal() * data.d;
    stacked.bottomLeftCorner(m, m).diagonal().setConstant(std::sqrt(lambda));
    beta = stacked.colPivHouseholderQr().solve(target);
  }
  CHARANIM_ASSERT(beta.allFinite());
  LinearFit fit;
  fit.alpha = beta.topRows(m);
  fit.affine = beta.bottomRows(3);
  fit.residual = data.d - phi * beta;
  return fit;
}

double weighted_rms(const Eigen::MatrixX2d& r, const Eigen::VectorXd& w) {
  const double sw = w.sum();
  return sw > 0 ? std::sqrt((w.asDiagonal() * r.rowwise().squaredNorm()).sum() / sw) : 0.0;
}

// Orientation of the anchors around p (Gaussian-weighted covariance, radius `radius`): the
// major axis of the local distribution is the contour direction (paper Fig. 5). Returns
// (θ, a) with a = (λ_major / λ_minor)^¼, since an ERBF has standard deviations σa and σ/a.
std::pair<double, double> local_orientation(const Data& data, const Eigen::Vector2d& p,
                                            double radius, double max_aspect) {
  const Eigen::ArrayXd g =
      (-(data.u.rowwise() - p.transpose()).rowwise().squaredNorm().array() / (2 * radius * radius))
          .exp() * data.w.array();
  const double total = g.sum();
  if (total <= 1e-12) return {0.0, 1.0};
  const Eigen::Vector2d mean = (data.u.transpose() * g.matrix()) / total;
  const Eigen::MatrixX2d c = data.u.rowwise() - mean.transpose();
  const Eigen::Matrix2d cov = c.transpose() * g.matrix().asDiagonal() * c / total;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d major = eig.eigenvectors().col(1);
  const double l0 = std::max(eig.eigenvalues()(0), 1e-12 * std::max(1e-300, eig.eigenvalues()(1)));
  const double aspect = std::pow(std::max(eig.eigenvalues()(1), 1e-300) / l0, 0.25);
  return {std::atan2(major.y(), major.x()), std::clamp(aspect, 1.0, max_aspect)};
}

struct Greedy {
  std::vector<EllipticKernel> kernels;
  Eigen::MatrixXd k;         // n × m kernel matrix of `kernels`
  LinearFit fit;             // for the current kernels
  std::vector<double> held_out_rms;  // after 0, 1, … kernels (when a hold-out is given)
};

// IRLS weight ρ'(s) of the robust loss at squared residual s (iteratively reweighted linear
// solves).
double loss_weight(const ErbfOptions& options, double scale, double s) {
  const double a = options.loss_scale / scale;
  switch (options.loss) {
    case RobustLoss::none: return 1.0;
    case RobustLoss::huber: return s <= a * a ? 1.0 : a / std::sqrt(s);
    case RobustLoss::cauchy: return 1.0 / (1.0 + s / (a * a));
  }
  return 1.0;
}

// solve_linear() under the robust loss: a few iteratively reweighted least-squares rounds with
// weights w ρ'(‖r‖²), so that outlier anchors neither pull the weights nor attract kernels.
LinearFit solve_robust(const Data& data, const Eigen::MatrixXd& k, const Eigen::VectorXd& w,
                       double lambda, const ErbfOptions& options, Eigen::VectorXd* effective) {
  LinearFit fit = solve_linear(data, k, w, lambda);
  Eigen::VectorXd we = w;
  if (options.loss != RobustLoss::none) {
    for (int round = 0; round < 4; ++round) {
      for (Eigen::Index j = 0; j < w.size(); ++j)
        we(j) = w(j) * loss_weight(options, data.scale, fit.residual.row(j).squaredNorm());
      fit = solve_linear(data, k, we, lambda);
    }
  }
  if (effective) *effective = we;
  return fit;
}

// Adds kernels one at a time (until `count`, or until `stop` says so) where the residual is
// largest. Candidates: the anchors with the largest weighted residual (at most four, apart
// from each other) × a few scales × (circular, along the local contour, twice as long); the
// candidate with the largest least-squares gain (φᵀWr)² / (φᵀWφ + λ) summed over x and y is
// added, then all weights and the affine part are re-solved (Eq. 8).
Greedy place_kernels(const Data& data, const Eigen::VectorXd& w, int count, bool elliptic,
                     const ErbfOptions& options, double lambda, const Eigen::VectorXd* held_out,
                     int patience) {
  Greedy g;
  g.k.resize(data.u.rows(), 0);
  Eigen::VectorXd we = w;  // w times the robust loss's IRLS weights
  g.fit = solve_robust(data, g.k, w, lambda, options, &we);
  auto held_rms = [&] { return weighted_rms(g.fit.residual, *held_out); };
  if (held_out) g.held_out_rms.push_back(held_rms());
  const double scales[] = {0.04, 0.08, 0.16, 0.32};
  const double max_initial_aspect = std::min(4.0, kMaxAspect);
  int stale = 0;
  for (int added = 0; added < count; ++added) {
    // Candidate positions: largest w‖r‖², at least 0.05 × extent apart.
    const Eigen::VectorXd energy = we.cwiseProduct(g.fit.residual.rowwise().squaredNorm());
    if (energy.maxCoeff() <= 0) break;
    std::vector<Eigen::Index> order(static_cast<std::size_t>(energy.size()));
    std::iota(order.begin(), order.end(), Eigen::Index{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](Eigen::Index a, Eigen::Index b) { return energy(a) > energy(b); });
    std::vector<Eigen::Vector2d> positions;
    for (Eigen::Index j : order) {
      if (energy(j) <= 0 || positions.size() >= 4) break;
      const Eigen::Vector2d p = data.u.row(j).transpose();
      bool apart = true;
      for (const auto& q : positions) apart = apart && (p - q).norm() >= 0.05;
      if (apart) positions.push_back(p);
    }
    const Eigen::MatrixX2d wr = we.asDiagonal() * g.fit.residual;
    double best_gain = -1;
    EllipticKernel best;
    Eigen::VectorXd best_col;
    for (const Eigen::Vector2d& p : positions) {
      for (double scale : scales) {
        const double sigma = std::clamp(scale, kMinSigma, kMaxSigma);
        std::vector<std::pair<double, double>> shapes = {{0.0, 1.0}};
        if (elliptic) {
          const auto [theta, aspect] = local_orientation(data, p, 2 * sigma, max_initial_aspect);
          if (aspect > 1.05) shapes.push_back({theta, aspect});
          shapes.push_back({theta, std::min(max_initial_aspect, 2 * aspect)});
        }
        for (const auto& [theta, aspect] : shapes) {
          EllipticKernel cand{p, theta, sigma, aspect};
          const Eigen::VectorXd col = kernel_column(data.u, cand);
          const double denom = col.dot(we.cwiseProduct(col)) + lambda;
          if (denom <= 0) continue;
          const double gain = (col.transpose() * wr).squaredNorm() / denom;
          if (gain > best_gain) {
            best_gain = gain;
            best = cand;
            best_col = col;
          }
        }
      }
    }
    if (best_gain <= 0) break;
    g.kernels.push_back(best);
    g.k.conservativeResize(Eigen::NoChange, g.k.cols() + 1);
    g.k.rightCols(1) = best_col;
    g.fit = solve_robust(data, g.k, w, lambda, options, &we);
    if (held_out) {
      const double prev = g.held_out_rms.back();
      const double now = held_rms();
      g.held_out_rms.push_back(now);
      stale = now > (1 - kMinGain) * prev ? stale + 1 : 0;
      if (stale >= patience) break;
      if (weighted_rms(g.fit.residual, w) * data.scale <= kTargetRmsPx) break;
    }
  }
  return g;
}

// ---- Joint refinement (Levenberg–Marquardt, Ceres) -------------------------------------------

// Parameter blocks of kernel i: centre (v_x, v_y), log σ, orientation (θ, log a) — elliptic
// only — and weight α_i; then one affine block (M_00, M_01, ε_x, M_10, M_11, ε_y).
struct Parameters {
  int m = 0;
  bool elliptic = true;
  std::vector<double> kernel;  // 7 per kernel: v_x, v_y, log σ, θ, log a, α_x, α_y
  double affine[6] = {0, 0, 0, 0, 0, 0};
  double* centre(int i) { return &kernel[7 * i]; }
  double* log_sigma(int i) { return &kernel[7 * i + 2]; }
  double* orient(int i) { return &kernel[7 * i + 3]; }
  double* alpha(int i) { return &kernel[7 * i + 5]; }
  const double* alpha(int i) const { return &kernel[7 * i + 5]; }
  const double* get(int i) const { return &kernel[7 * i]; }
  EllipticKernel kernel_at(int i) const {
    const double* p = get(i);
    return EllipticKernel{{p[0], p[1]}, p[3], std::exp(p[2]), std::exp(p[4])};
  }
};

// Residuals of a chunk of anchors: for anchor j, √w_j (F(u_j) − d_j) (2 values), with the
// analytic Jacobian of every block (kernel_jet gives ∂k/∂(v, log σ, θ, log a); ∂F/∂α_i = k_i I;
// ∂F/∂affine = [u 1] per row). Anchors are grouped in chunks so that Ceres sees few residual
// blocks (its per-block overhead dominates otherwise).
//
// A robust loss ρ is folded in exactly, per anchor: with s = ‖r‖², the residual becomes
// r̃ = g(s) r with g = √(ρ(s)/s), so that ‖r̃‖² = ρ(s) (the cost Levenberg–Marquardt accepts or
// rejects steps on is the robust cost itself), and its Jacobian is the exact derivative
// J̃ = (g I + 2 g'(s) r rᵀ) J, g' = (ρ'(s) s − ρ(s)) / (2 s² g).
class ChunkCost final : public ceres::CostFunction {
 public:
  ChunkCost(Eigen::MatrixX2d u, Eigen::MatrixX2d d, Eigen::VectorXd sqrt_w, int m, bool elliptic,
            std::shared_ptr<const ceres::LossFunction> loss)
      : u_(std::move(u)), d_(std::move(d)), sqrt_w_(std::move(sqrt_w)), m_(m), elliptic_(elliptic),
        loss_(std::move(loss)) {
    set_num_residuals(static_cast<int>(2 * u_.rows()));
    for (int i = 0; i < m; ++i) {
      mutable_parameter_block_sizes()->push_back(2);
      mutable_parameter_block_sizes()->push_back(1);
      if (elliptic) mutable_parameter_block_sizes()->push_back(2);
      mutable_parameter_block_sizes()->push_back(2);
    }
    mutable_parameter_block_sizes()->push_back(6);
  }

  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    const int stride = elliptic_ ? 4 : 3;
    const int blocks = m_ * stride + 1;
    const Eigen::Index count = u_.rows();
    const double* aff = p[m_ * stride];
    std::vector<EllipticKernel> ks(static_cast<std::size_t>(m_));
    for (int i = 0; i < m_; ++i) {
      const double* centre = p[i * stride];
      const double* orient = elliptic_ ? p[i * stride + 2] : nullptr;
      ks[static_cast<std::size_t>(i)] = EllipticKernel{{centre[0], centre[1]},
                                                       orient ? orient[0] : 0.0,
                                                       std::exp(p[i * stride + 1][0]),
                                                       orient ? std::exp(orient[1]) : 1.0};
    }
    std::vector<double> cos_t(static_cast<std::size_t>(m_)), sin_t(static_cast<std::size_t>(m_));
    for (int i = 0; i < m_; ++i) {
      cos_t[static_cast<std::size_t>(i)] = std::cos(ks[static_cast<std::size_t>(i)].theta);
      sin_t[static_cast<std::size_t>(i)] = std::sin(ks[static_cast<std::size_t>(i)].theta);
    }
    for (Eigen::Index j = 0; j < count; ++j) {
      const Eigen::Vector2d u = u_.row(j).transpose();
      const double sw = sqrt_w_(j);
      const int r0 = static_cast<int>(2 * j), r1 = r0 + 1;
      double f0 = aff[0] * u.x() + aff[1] * u.y() + aff[2] - d_(j, 0);
      double f1 = aff[3] * u.x() + aff[4] * u.y() + aff[5] - d_(j, 1);
      for (int i = 0; i < m_; ++i) {
        const double* alpha = p[i * stride + stride - 1];
        const KernelJet jet = kernel_jet(ks[static_cast<std::size_t>(i)], cos_t[static_cast<std::size_t>(i)],
                                         sin_t[static_cast<std::size_t>(i)], u);
        f0 += alpha[0] * jet.value;
        f1 += alpha[1] * jet.value;
        if (!jacobians) continue;
        const double s0 = sw * alpha[0], s1 = sw * alpha[1];
        if (double* jc = jacobians[i * stride]) {  // (2·count) × 2, row-major
          jc[2 * r0] = s0 * jet.d_params(0);
          jc[2 * r0 + 1] = s0 * jet.d_params(1);
          jc[2 * r1] = s1 * jet.d_params(0);
          jc[2 * r1 + 1] = s1 * jet.d_params(1);
        }
        if (double* jc = jacobians[i * stride + 1]) {  // (2·count) × 1
          jc[r0] = s0 * jet.d_params(2);
          jc[r1] = s1 * jet.d_params(2);
        }
        if (elliptic_) {
          if (double* jc = jacobians[i * stride + 2]) {  // (2·count) × 2
            jc[2 * r0] = s0 * jet.d_params(3);
            jc[2 * r0 + 1] = s0 * jet.d_params(4);
            jc[2 * r1] = s1 * jet.d_params(3);
            jc[2 * r1 + 1] = s1 * jet.d_params(4);
          }
        }
        if (double* jc = jacobians[i * stride + stride - 1]) {  // (2·count) × 2
          jc[2 * r0] = sw * jet.value;
          jc[2 * r0 + 1] = 0;
          jc[2 * r1] = 0;
          jc[2 * r1 + 1] = sw * jet.value;
        }
      }
      double e0 = sw * f0, e1 = sw * f1;
      if (jacobians && jacobians[m_ * stride]) {
        double* jc = jacobians[m_ * stride];  // (2·count) × 6
        const double row0[6] = {u.x(), u.y(), 1, 0, 0, 0};
        const double row1[6] = {0, 0, 0, u.x(), u.y(), 1};
        for (int c = 0; c < 6; ++c) {
          jc[6 * r0 + c] = sw * row0[c];
          jc[6 * r1 + c] = sw * row1[c];
        }
      }
      if (loss_) fold_loss(r0, r1, blocks, jacobians, e0, e1);
      residuals[r0] = e0;
      residuals[r1] = e1;
    }
    return true;
  }

 private:
  // The robust loss folded into anchor j's residual pair (rows r0, r1) and their Jacobian rows
  // in every block (see above).
  void fold_loss(int r0, int r1, int blocks, double** jacobians, double& e0, double& e1) const {
    const double sq = e0 * e0 + e1 * e1;
    double rho[3];
    loss_->Evaluate(sq, rho);
    double g = 1, dg = 0;
    if (sq > 1e-30) {
      g = std::sqrt(rho[0] / sq);
      dg = (rho[1] * sq - rho[0]) / (2 * sq * sq * g);
    } else {
      dg = rho[2] / 4;  // ρ(s) ≈ s + ρ''(0) s²/2 near 0
    }
    if (jacobians) {
      // Row pair (r0, r1) of every block: J̃ = (g I + 2 g' r rᵀ) J.
      const double a00 = g + 2 * dg * e0 * e0, a01 = 2 * dg * e0 * e1, a11 = g + 2 * dg * e1 * e1;
      for (int b = 0; b < blocks; ++b) {
        double* jc = jacobians[b];
        if (!jc) continue;
        const int size = parameter_block_sizes()[static_cast<std::size_t>(b)];
        for (int c = 0; c < size; ++c) {
          const double x0 = jc[size * r0 + c], x1 = jc[size * r1 + c];
          jc[size * r0 + c] = a00 * x0 + a01 * x1;
          jc[size * r1 + c] = a01 * x0 + a11 * x1;
        }
      }
    }
    e0 *= g;
    e1 *= g;
  }

  Eigen::MatrixX2d u_, d_;
  Eigen::VectorXd sqrt_w_;
  int m_;
  bool elliptic_;
  std::shared_ptr<const ceres::LossFunction> loss_;
};

// Variable projection (Golub & Pereyra 1973): for fixed kernel shapes, the weights α and the
// affine part are the ridge least-squares solution of Eq. 8, so Levenberg–Marquardt needs to see
// only the shapes (centres, log σ and — elliptic — θ, log a). With Ψ = W^½ [K | u 1] (n × (m+3)),
// y = W^½ d and A = ΨᵀΨ + Λ (Λ = λ on the α rows, a tiny ridge on the affine rows):
//   β(θ) = A⁻¹ Ψᵀ y,   residuals r = Ψβ − y (2 per anchor) and √λ α (2 per kernel),
// the same objective as the joint problem at its optimal weights. A shape parameter θ_k of
// kernel i changes only column i of Ψ, by v = W^½ ∂k_i/∂θ_k, so the exact derivative is cheap:
//   dβ = −z,  z = A⁻¹ (Ψᵀ v α_iᵀ + e_i vᵀ r_top),   d r_top = v α_iᵀ − Ψ z,   d r_α = −√λ z_α.
// Fewer unknowns per iteration (5 per kernel instead of 7, no affine block) and no weights to
// wander away from their optimum: fewer, cheaper iterations (the speed setting).
class ProjectedCost final : public ceres::CostFunction {
 public:
  ProjectedCost(Eigen::MatrixX2d u, Eigen::MatrixX2d d, Eigen::VectorXd sqrt_w, int m, bool elliptic,
                double lambda)
      : u_(std::move(u)), y_(sqrt_w.asDiagonal() * d), sqrt_w_(std::move(sqrt_w)), m_(m),
        elliptic_(elliptic), lambda_(lambda) {
    set_num_residuals(static_cast<int>(2 * u_.rows() + 2 * m));
    for (int i = 0; i < m; ++i) {
      mutable_parameter_block_sizes()->push_back(2);
      mutable_parameter_block_sizes()->push_back(1);
      if (elliptic) mutable_parameter_block_sizes()->push_back(2);
    }
  }

  int stride() const { return elliptic_ ? 3 : 2; }

  std::vector<EllipticKernel> kernels(double const* const* p) const {
    std::vector<EllipticKernel> ks(static_cast<std::size_t>(m_));
    for (int i = 0; i < m_; ++i) {
      const double* centre = p[i * stride()];
      const double* orient = elliptic_ ? p[i * stride() + 2] : nullptr;
      ks[static_cast<std::size_t>(i)] = EllipticKernel{{centre[0], centre[1]}, orient ? orient[0] : 0.0,
                                                       std::exp(p[i * stride() + 1][0]),
                                                       orient ? std::exp(orient[1]) : 1.0};
    }
    return ks;
  }

  // β = [α; affine rows] for the kernels (the solve of Eq. 8), and Ψ; `k` is the kernel matrix
  // when the caller has it.
  Eigen::MatrixX2d solve(const std::vector<EllipticKernel>& ks, Eigen::MatrixXd* psi_out,
                         Eigen::LDLT<Eigen::MatrixXd>* ldlt_out, const Eigen::MatrixXd* k = nullptr) const {
    Eigen::MatrixXd psi = sqrt_w_.asDiagonal() * design_matrix(u_, k ? *k : kernel_matrix(u_, ks));
    Eigen::MatrixXd a = psi.transpose() * psi;
    add_ridge(a, m_, lambda_);
    Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
    Eigen::MatrixX2d beta = ldlt.solve(psi.transpose() * y_);
    if (psi_out) *psi_out = std::move(psi);
    if (ldlt_out) *ldlt_out = std::move(ldlt);
    return beta;
  }

  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    const Eigen::Index n = u_.rows();
    const std::vector<EllipticKernel> ks = kernels(p);
    // With Jacobians: the kernel values and V (n × 5m, columns i·5 + k, k = v_x, v_y, log σ, θ,
    // log a: W^½ ∂k_i/∂θ_k) in one pass over the anchors.
    const int per = 5;
    Eigen::MatrixXd kmat, v;
    if (jacobians) {
      kmat.resize(n, m_);
      v.resize(n, per * m_);
      for (int i = 0; i < m_; ++i) {
        const EllipticKernel& k = ks[static_cast<std::size_t>(i)];
        const double c = std::cos(k.theta), s = std::sin(k.theta);
        for (Eigen::Index j = 0; j < n; ++j) {
          const KernelJet jet = kernel_jet(k, c, s, u_.row(j).transpose());
          kmat(j, i) = jet.value;
          for (int q = 0; q < per; ++q) v(j, per * i + q) = sqrt_w_(j) * jet.d_params(q);
        }
      }
    }
    Eigen::MatrixXd psi;
    Eigen::LDLT<Eigen::MatrixXd> ldlt;
    const Eigen::MatrixX2d beta = solve(ks, &psi, &ldlt, jacobians ? &kmat : nullptr);
    if (!beta.allFinite()) return false;
    const Eigen::MatrixX2d r_top = psi * beta - y_;
    const double sl = std::sqrt(lambda_);
    for (Eigen::Index j = 0; j < n; ++j) {
      residuals[2 * j] = r_top(j, 0);
      residuals[2 * j + 1] = r_top(j, 1);
    }
    for (int i = 0; i < m_; ++i) {
      residuals[2 * n + 2 * i] = sl * beta(i, 0);
      residuals[2 * n + 2 * i + 1] = sl * beta(i, 1);
    }
    if (!jacobians) return true;

    const Eigen::MatrixXd psi_v = psi.transpose() * v;      // (m+3) × 5m
    const Eigen::MatrixXd v_r = v.transpose() * r_top;       // 5m × 2
    // Right-hand sides for z, two per shape parameter (x and y displacement).
    Eigen::MatrixXd rhs(m_ + 3, 2 * per * m_);
    for (int i = 0; i < m_; ++i)
      for (int k = 0; k < per; ++k) {
        const int col = per * i + k;
        for (int c = 0; c < 2; ++c) {
          rhs.col(2 * col + c) = psi_v.col(col) * beta(i, c);
          rhs(i, 2 * col + c) += v_r(col, c);
        }
      }
    const Eigen::MatrixXd z = ldlt.solve(rhs);               // (m+3) × 10m
    const Eigen::MatrixXd psi_z = psi * z;                   // n × 10m
    for (int i = 0; i < m_; ++i) {
      // Parameter k of kernel i lives in block (i, slot) at index `at`.
      for (int k = 0; k < per; ++k) {
        if (!elliptic_ && k >= 3) continue;
        const int slot = k < 2 ? 0 : (k == 2 ? 1 : 2);
        const int size = k < 2 ? 2 : (k == 2 ? 1 : 2);
        const int at = k < 2 ? k : (k == 2 ? 0 : k - 3);
        double* jc = jacobians[i * stride() + slot];
        if (!jc) continue;
        const int col = per * i + k;
        for (Eigen::Index j = 0; j < n; ++j)
          for (int c = 0; c < 2; ++c) {
            jc[(2 * j + c) * size + at] = v(j, col) * beta(i, c) - psi_z(j, 2 * col + c);
          }
        for (int q = 0; q < m_; ++q)
          for (int c = 0; c < 2; ++c) jc[(2 * n + 2 * q + c) * size + at] = -sl * z(q, 2 * col + c);
      }
    }
    return true;
  }

 private:
  Eigen::MatrixX2d u_, y_;
  Eigen::VectorXd sqrt_w_;
  int m_;
  bool elliptic_;
  double lambda_;
};

// The ridge of Eq. 8 kept during refinement: √λ α_i.
class RidgeCost final : public ceres::SizedCostFunction<2, 2> {
 public:
  explicit RidgeCost(double sqrt_lambda) : s_(sqrt_lambda) {}
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    r[0] = s_ * p[0][0];
    r[1] = s_ * p[0][1];
    if (j && j[0]) {
      j[0][0] = s_;
      j[0][1] = 0;
      j[0][2] = 0;
      j[0][3] = s_;
    }
    return true;
  }

 private:
  double s_;
};

// Penalty κ · (distance of x[index] outside [lo, hi]) — zero inside the limits.
class LimitCost final : public ceres::CostFunction {
 public:
  // The block holds index + 1 values (log σ: index 0 of 1; orientation: log a is index 1 of 2).
  LimitCost(double lo, double hi, double stiffness, int index = 0)
      : lo_(lo), hi_(hi), k_(stiffness), index_(index) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(index + 1);
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    const double x = p[0][index_];
    const double out = x > hi_ ? x - hi_ : (x < lo_ ? x - lo_ : 0.0);
    r[0] = k_ * out;
    if (j && j[0]) {
      const int size = parameter_block_sizes()[0];
      for (int c = 0; c < size; ++c) j[0][c] = 0;
      j[0][index_] = out != 0.0 ? k_ : 0.0;
    }
    return true;
  }

 private:
  double lo_, hi_, k_;
  int index_;
};

std::shared_ptr<const ceres::LossFunction> make_loss(RobustLoss loss, double a) {
  switch (loss) {
    case RobustLoss::none: return nullptr;
    case RobustLoss::huber: return std::make_shared<ceres::HuberLoss>(a);
    case RobustLoss::cauchy: return std::make_shared<ceres::CauchyLoss>(a);
  }
  return nullptr;
}

struct RefineResult {
  ceres::Solver::Summary summary;
  bool ran = false;
};

// The anchor residuals of the refinement: one variable-projection cost over all `used` anchors
// (returned, to recover the weights afterwards), or chunks of the joint problem's.
const ProjectedCost* add_anchor_costs(ceres::Problem& problem, const Data& data,
                                      const std::vector<Eigen::Index>& used, bool projected,
                                      const Parameters& params, const ErbfOptions& options,
                                      double lambda, const std::vector<double*>& blocks) {
  const int m = params.m;
  if (projected) {
    Eigen::MatrixX2d u(used.size(), 2), d(used.size(), 2);
    Eigen::VectorXd sw(used.size());
    for (std::size_t c = 0; c < used.size(); ++c) {
      u.row(c) = data.u.row(used[c]);
      d.row(c) = data.d.row(used[c]);
      sw(c) = std::sqrt(data.w(used[c]));
    }
    auto* cost = new ProjectedCost(u, d, sw, m, params.elliptic, lambda);
    problem.AddResidualBlock(cost, nullptr, blocks);
    return cost;
  }
  const auto loss = make_loss(options.loss, options.loss_scale / data.scale);
  constexpr std::size_t kChunk = 32;
  for (std::size_t start = 0; start < used.size(); start += kChunk) {
    const std::size_t count = std::min(kChunk, used.size() - start);
    Eigen::MatrixX2d u(count, 2), d(count, 2);
    Eigen::VectorXd sw(count);
    for (std::size_t c = 0; c < count; ++c) {
      const Eigen::Index j = used[start + c];
      u.row(c) = data.u.row(j);
      d.row(c) = data.d.row(j);
      sw(c) = std::sqrt(data.w(j));
    }
    problem.AddResidualBlock(new ChunkCost(u, d, sw, m, params.elliptic, loss), nullptr, blocks);
  }
  return nullptr;
}

// Limits as stiff penalties rather than hard bounds (Ceres handles bounds with a projected line
// search that costs extra Jacobian evaluations): σ within [kMinSigma, kMaxSigma] × extent, a
// within [1/kMaxAspect, kMaxAspect]. Inside the limits the penalty is zero.
void add_limit_costs(ceres::Problem& problem, Parameters& params, double total_w) {
  const double stiffness = 10 * std::sqrt(std::max(total_w, 1e-12));
  const double log_a = std::log(kMaxAspect);
  for (int i = 0; i < params.m; ++i) {
    problem.AddResidualBlock(new LimitCost(std::log(kMinSigma), std::log(kMaxSigma), stiffness),
                             nullptr, params.log_sigma(i));
    if (params.elliptic) {
      problem.AddResidualBlock(new LimitCost(-log_a, log_a, stiffness, 1), nullptr, params.orient(i));
    }
  }
}

ceres::Solver::Options solver_options(int max_iterations) {
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  solver.max_num_iterations = max_iterations;
  solver.function_tolerance = 1e-6;
  solver.gradient_tolerance = 1e-12;
  solver.parameter_tolerance = 1e-9;
  solver.num_threads = 1;  // same input, same bytes out
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  return solver;
}

RefineResult refine(const Data& data, const std::vector<Eigen::Index>& rows, Parameters& params,
                    const ErbfOptions& options, double lambda) {
  RefineResult result;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const int m = params.m;
  // Variable projection needs the plain least-squares objective (no robust loss).
  const bool projected = options.variable_projection && options.loss == RobustLoss::none;
  std::vector<double*> blocks;
  for (int i = 0; i < m; ++i) {
    blocks.push_back(params.centre(i));
    blocks.push_back(params.log_sigma(i));
    if (params.elliptic) blocks.push_back(params.orient(i));
    if (!projected) blocks.push_back(params.alpha(i));
  }
  if (!projected) blocks.push_back(params.affine);
  std::vector<Eigen::Index> used;
  for (Eigen::Index j : rows)
    if (data.w(j) > 0) used.push_back(j);
  const ProjectedCost* projected_cost =
      add_anchor_costs(problem, data, used, projected, params, options, lambda, blocks);
  if (lambda > 0 && !projected)
    for (int i = 0; i < m; ++i) problem.AddResidualBlock(new RidgeCost(std::sqrt(lambda)), nullptr, params.alpha(i));
  double total_w = 0;
  for (Eigen::Index j : used) total_w += data.w(j);
  add_limit_costs(problem, params, total_w);
  ceres::Solve(solver_options(options.max_iterations), &problem, &result.summary);
  if (projected_cost) {
    // The weights and the affine part at the refined shapes (Eq. 8).
    std::vector<const double*> p(blocks.begin(), blocks.end());
    const Eigen::MatrixX2d beta = projected_cost->solve(projected_cost->kernels(p.data()), nullptr, nullptr);
    for (int i = 0; i < m; ++i) {
      params.alpha(i)[0] = beta(i, 0);
      params.alpha(i)[1] = beta(i, 1);
    }
    for (int c = 0; c < 2; ++c)
      for (int r = 0; r < 3; ++r) params.affine[3 * c + r] = beta(m + r, c);
  }
  result.ran = true;
  return result;
}

// Anchors for refinement: all, or every k-th in input order (contour anchors come in contour
// order, so this keeps them evenly spread along each contour).
std::vector<Eigen::Index> refinement_rows(const Data& data, int limit) {
  std::vector<Eigen::Index> rows;
  const Eigen::Index n = data.u.rows();
  const Eigen::Index stride = (limit <= 0 || n <= limit) ? 1 : (n + limit - 1) / limit;
  for (Eigen::Index j = 0; j < n; j += stride) rows.push_back(j);
  return rows;
}

// The anchors `rows` of `data` (same normalisation).
Data select_rows(const Data& data, const std::vector<Eigen::Index>& rows) {
  Data out;
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  out.u.resize(n, 2);
  out.d.resize(n, 2);
  out.w.resize(n);
  for (Eigen::Index r = 0; r < n; ++r) {
    out.u.row(r) = data.u.row(rows[static_cast<std::size_t>(r)]);
    out.d.row(r) = data.d.row(rows[static_cast<std::size_t>(r)]);
    out.w(r) = data.w(rows[static_cast<std::size_t>(r)]);
  }
  out.centre = data.centre;
  out.scale = data.scale;
  out.lo = data.lo;
  out.hi = data.hi;
  return out;
}

// F(u) − d over `data` for the field of `params` (normalised units).
Eigen::MatrixX2d residual_of(const Parameters& params, const Data& data) {
  std::vector<EllipticKernel> ks;
  for (int i = 0; i < params.m; ++i) ks.push_back(params.kernel_at(i));
  const Eigen::MatrixXd k = kernel_matrix(data.u, ks);
  const Eigen::Index n = data.u.rows();
  Eigen::MatrixX2d pred = Eigen::MatrixX2d::Zero(n, 2);
  if (params.m > 0) {
    pred = k * Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>>(
                   params.kernel.data(), params.m, 7).rightCols<2>();
  }
  pred.col(0) += data.u * Eigen::Vector2d(params.affine[0], params.affine[1]) +
                 Eigen::VectorXd::Constant(n, params.affine[2]);
  pred.col(1) += data.u * Eigen::Vector2d(params.affine[3], params.affine[4]) +
                 Eigen::VectorXd::Constant(n, params.affine[5]);
  return data.d - pred;
}

// Throws for anchors no field can be fitted to.
void check_anchors(const Anchors& anchors) {
  const Eigen::Index n = anchors.size();
  if (n == 0) throw Error(ErrorCode::nothing_to_animate, "no anchors to fit a displacement field to");
  if (anchors.to.rows() != n || anchors.weight.size() != n)
    throw Error(ErrorCode::internal, "anchors: from, to and weight differ in length");
  if (!anchors.from.allFinite() || !anchors.to.allFinite() || !anchors.weight.allFinite())
    throw Error(ErrorCode::nothing_to_animate,
                "anchors contain NaN or infinite coordinates or weights: cannot fit a field");
  if ((anchors.weight.array() < 0).any() || anchors.weight.sum() <= 0)
    throw Error(ErrorCode::nothing_to_animate, "anchor weights must be ≥ 0 and not all zero");
}

// The number of kernels to place on the working set: options.kernels capped so that parameters
// never outnumber the residuals, or with kernels = 0 the model order by residual analysis:
// greedy placement on 4 of every 5 anchors, held-out rms on the fifth; keep adding while a
// kernel lowers it by ≥ kMinGain (two misses in a row stop), then take the count after the last
// kernel that did.
int kernel_count(const Data& work, bool elliptic, const ErbfOptions& options, double lambda_work,
                 std::ostringstream& message) {
  const Eigen::Index used = (work.w.array() > 0).count();
  const int per_kernel = elliptic ? 7 : 5;
  const int cap = static_cast<int>(std::max<Eigen::Index>(0, (2 * used - 6) / per_kernel));
  int m = options.kernels;
  if (m == 0) {
    const int limit = std::min(kMaxKernels, cap);
    if (used < 20 || limit <= 0) return limit;
    Eigen::VectorXd train = work.w, held = work.w;
    for (Eigen::Index j = 0; j < work.u.rows(); ++j) (j % 5 == 4 ? train : held)(j) = 0;
    const Greedy g = place_kernels(work, train, limit, elliptic, options, lambda_work * 0.8, &held, 2);
    for (std::size_t i = 1; i < g.held_out_rms.size(); ++i)
      if (g.held_out_rms[i] <= (1 - kMinGain) * g.held_out_rms[i - 1]) m = static_cast<int>(i);
    message << "kernel count " << m << " chosen by held-out residual; ";
  } else if (m > cap) {
    message << "kernel count capped at " << cap << " (only " << used << " anchors); ";
    m = cap;
  }
  return m;
}

// Sets the weights and the affine part of `params` from a linear solve.
void load_linear(Parameters& params, const LinearFit& fit) {
  for (int i = 0; i < params.m; ++i) {
    params.alpha(i)[0] = fit.alpha(i, 0);
    params.alpha(i)[1] = fit.alpha(i, 1);
  }
  for (int c = 0; c < 2; ++c)
    for (int r = 0; r < 3; ++r) params.affine[3 * c + r] = fit.affine(r, c);
}

// The refinement's start from a greedy placement.
Parameters from_greedy(const Greedy& gr, bool elliptic) {
  Parameters p;
  p.m = static_cast<int>(gr.kernels.size());
  p.elliptic = elliptic;
  p.kernel.resize(static_cast<std::size_t>(7 * p.m));
  for (int i = 0; i < p.m; ++i) {
    const EllipticKernel& k = gr.kernels[static_cast<std::size_t>(i)];
    p.centre(i)[0] = k.center.x();
    p.centre(i)[1] = k.center.y();
    p.log_sigma(i)[0] = std::log(k.sigma);
    p.orient(i)[0] = elliptic ? k.theta : 0.0;
    p.orient(i)[1] = elliptic ? std::log(k.aspect) : 0.0;
  }
  load_linear(p, gr.fit);
  return p;
}

// ½ Σ w ρ(‖r‖²) + ½ λ Σ ‖α‖² over all anchors (r in normalised units), in px².
double fit_cost(const Eigen::MatrixX2d& r, const Data& data, const Parameters& params,
                const ErbfOptions& options, double lambda) {
  double c = 0;
  for (Eigen::Index j = 0; j < r.rows(); ++j) {
    const double s = r.row(j).squaredNorm();
    double rho = s;
    const double a = options.loss_scale / data.scale;
    if (options.loss == RobustLoss::huber) rho = s <= a * a ? s : 2 * a * std::sqrt(s) - a * a;
    if (options.loss == RobustLoss::cauchy) rho = a * a * std::log1p(s / (a * a));
    c += data.w(j) * rho;
  }
  double ridge = 0;
  for (int i = 0; i < params.m; ++i)
    ridge += lambda * (params.alpha(i)[0] * params.alpha(i)[0] + params.alpha(i)[1] * params.alpha(i)[1]);
  return 0.5 * (c + ridge) * data.scale * data.scale;
}

struct Refinement {
  bool converged = true;
  int iterations = 0;
};

// Step 3–4 of the outline: Levenberg–Marquardt from the placement, and for an elliptic fit from
// the refined circular fit freed to be elliptic (as the second start, or as the only one).
Refinement refine_starts(const Data& work, Parameters& params, bool elliptic, bool placed_elliptic,
                         const ErbfOptions& options, double lambda_work, std::ostringstream& message) {
  const int m = params.m;
  std::vector<Eigen::Index> all(static_cast<std::size_t>(work.u.rows()));
  std::iota(all.begin(), all.end(), Eigen::Index{0});
  RefineResult r = refine(work, all, params, options, lambda_work);
  if (elliptic && !placed_elliptic) {
    params.elliptic = true;  // the refined circular fit, now with free shapes
    r = refine(work, all, params, options, lambda_work);
    message << "elliptic refinement of the circular fit (circular start only); ";
  } else if (elliptic && options.circular_start) {
    // Second start: the refined circular fit, then freed to be elliptic. Levenberg–Marquardt
    // only lowers the cost, so the elliptic fit is never worse than the circular one.
    const Greedy gc = place_kernels(work, work.w, m, false, options, lambda_work, nullptr, 0);
    if (static_cast<int>(gc.kernels.size()) == m) {
      Parameters pc = from_greedy(gc, false);
      refine(work, all, pc, options, lambda_work);
      pc.elliptic = true;  // θ = 0, log a = 0: the same field, now with free shapes
      const RefineResult rc = refine(work, all, pc, options, lambda_work);
      if (rc.summary.final_cost < r.summary.final_cost) {
        params = pc;
        r = rc;
        message << "elliptic refinement of the circular fit (better than the elliptic start); ";
      }
    }
  }
  message << "Levenberg–Marquardt: " << ceres::TerminationTypeToString(r.summary.termination_type);
  return Refinement{r.summary.termination_type == ceres::CONVERGENCE,
                    static_cast<int>(r.summary.iterations.size()) - 1};
}

// Placed and refined on a working subset: the weights and the affine part re-solved on all
// anchors (Eq. 8), with the robust loss's IRLS weights if one is used.
void resolve_on_all(const Data& data, Parameters& params, const ErbfOptions& options, double lambda) {
  std::vector<EllipticKernel> ks;
  for (int i = 0; i < params.m; ++i) ks.push_back(params.kernel_at(i));
  const Eigen::MatrixXd k = kernel_matrix(data.u, ks);
  Eigen::VectorXd w = data.w;
  if (options.loss != RobustLoss::none) {
    const Eigen::MatrixX2d r = residual_of(params, data);
    for (Eigen::Index j = 0; j < w.size(); ++j)
      w(j) *= loss_weight(options, data.scale, r.row(j).squaredNorm());
  }
  load_linear(params, solve_linear(data, k, w, lambda));
}

// The field of `params` back in pixels: u = centre + scale u', d = scale d'.
ErbfField field_in_pixels(const Parameters& params, const Data& data, bool elliptic) {
  std::vector<EllipticKernel> kernels;
  Eigen::MatrixX2d weights(params.m, 2);
  for (int i = 0; i < params.m; ++i) {
    EllipticKernel k = params.kernel_at(i);
    if (!elliptic) {
      k.theta = 0;
      k.aspect = 1;
    }
    k.center = data.centre + data.scale * k.center;
    k.sigma *= data.scale;
    kernels.push_back(k);
    weights(i, 0) = data.scale * params.alpha(i)[0];
    weights(i, 1) = data.scale * params.alpha(i)[1];
  }
  Eigen::Matrix2d linear;
  linear << params.affine[0], params.affine[1], params.affine[3], params.affine[4];
  const Eigen::Vector2d offset =
      data.scale * Eigen::Vector2d(params.affine[2], params.affine[5]) - linear * data.centre;
  ErbfField field(std::move(kernels), weights, linear, offset);
  CHARANIM_ASSERT(field.weights().allFinite() && field.linear().allFinite() && field.offset().allFinite());
  return field;
}

}  // namespace

std::unique_ptr<ceres::CostFunction> make_erbf_anchor_cost(const Eigen::MatrixX2d& u,
                                                           const Eigen::MatrixX2d& d,
                                                           const Eigen::VectorXd& sqrt_w,
                                                           int kernels, bool elliptic,
                                                           RobustLoss loss, double loss_scale) {
  return std::make_unique<ChunkCost>(u, d, sqrt_w, kernels, elliptic, make_loss(loss, loss_scale));
}

std::unique_ptr<ceres::CostFunction> make_erbf_projected_cost(const Eigen::MatrixX2d& u,
                                                              const Eigen::MatrixX2d& d,
                                                              const Eigen::VectorXd& sqrt_w,
                                                              int kernels, bool elliptic,
                                                              double lambda) {
  return std::make_unique<ProjectedCost>(u, d, sqrt_w, kernels, elliptic, lambda);
}

ErbfField fit_erbf(const Anchors& anchors, const ErbfOptions& options, FitSummary* summary) {
  ensure_valid(options);
  check_anchors(anchors);
  const Eigen::Index n = anchors.size();
  const bool elliptic = options.shape == KernelShape::elliptic;
  const Data data = normalise(anchors);
  const double lambda = options.ridge * data.w.sum();
  std::ostringstream message;

  // The working set: with `refine_anchors`, kernel placement, model order and the joint
  // refinement see at most that many anchors, evenly spread (every k-th in input order, which
  // keeps contour anchors spread along each contour); the weights and the affine part are then
  // re-solved on all anchors (Eq. 8). The cost of the fit then no longer grows with the anchors.
  const std::vector<Eigen::Index> rows = refinement_rows(data, options.refine_anchors);
  const bool subset = rows.size() < static_cast<std::size_t>(n);
  const Data work = subset ? select_rows(data, rows) : data;
  const double lambda_work = options.ridge * work.w.sum();
  int m = kernel_count(work, elliptic, options, lambda_work, message);

  // Greedy placement and linear weights; without the elliptic start, an ERBF fit starts from
  // the circular placement only.
  const bool place_elliptic = elliptic && options.elliptic_start;
  const Greedy g = place_kernels(work, work.w, m, place_elliptic, options, lambda_work, nullptr, 0);
  m = static_cast<int>(g.kernels.size());
  Parameters params = from_greedy(g, place_elliptic);
  const double initial_cost =
      fit_cost(subset ? residual_of(params, data) : g.fit.residual, data, params, options, lambda);

  Refinement refined;
  if (m > 0 && options.max_iterations > 0) {
    refined = refine_starts(work, params, elliptic, place_elliptic, options, lambda_work, message);
  } else {
    message << (m == 0 ? "affine least squares, no kernels" : "linear least squares only (max_iterations = 0)");
  }
  if (subset) {
    resolve_on_all(data, params, options, lambda);
    message << "; kernels placed and refined on " << work.u.rows() << " of " << n << " anchors";
  }
  ErbfField field = field_in_pixels(params, data, elliptic);

  if (summary) {
    const Eigen::MatrixX2d r = anchors.displacement() - field.evaluate(anchors.from);
    summary->method = to_string(options.shape);
    summary->kernels = m;
    summary->converged = refined.converged;
    summary->iterations = refined.iterations;
    summary->initial_cost = initial_cost;
    summary->final_cost = fit_cost(r / data.scale, data, params, options, lambda);
    summary->rms_px = std::sqrt(r.squaredNorm() / static_cast<double>(n));
    summary->message = message.str();
  }
  return field;
}

}  // namespace charanim
