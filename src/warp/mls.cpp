// Moving least squares deformation (Schaefer, McPhail & Warren 2006), evaluated with sums
// centred on the evaluation point; see warp/mls.hpp for the formulas.
#include "charanim/warp/mls.hpp"

#include <cmath>
#include <limits>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/warp/lattice_field.hpp"

namespace charanim {

const char* to_string(MlsTransform transform) { return enum_name(transform); }

std::optional<std::string> MlsOptions::validate() const {
  if (transform != MlsTransform::affine && transform != MlsTransform::similarity &&
      transform != MlsTransform::rigid)
    return std::string("mls transform must be affine, similarity or rigid");
  return first_problem(
      {check_range("mls alpha", alpha, 0.1, 4.0), check_range("mls step", step, 1, 256)});
}

MlsField::MlsField(const Anchors& anchors, const MlsOptions& options) : options_(options) {
  ensure_valid(options);
  const Eigen::Index n = anchors.size();
  CHARANIM_ASSERT(anchors.to.rows() == n && anchors.weight.size() == n);
  if (!anchors.from.allFinite() || !anchors.to.allFinite() || !anchors.weight.allFinite())
    throw Error(ErrorCode::nothing_to_animate,
                "anchors contain NaN or infinite coordinates or weights: cannot fit a field");
  const Eigen::Index kept = (anchors.weight.array() > 0).count();
  px_.resize(kept);
  py_.resize(kept);
  ex_.resize(kept);
  ey_.resize(kept);
  c_.resize(kept);
  for (Eigen::Index j = 0, k = 0; j < n; ++j) {
    if (!(anchors.weight(j) > 0)) continue;
    px_(k) = anchors.from(j, 0);
    py_(k) = anchors.from(j, 1);
    ex_(k) = anchors.to(j, 0) - anchors.from(j, 0);
    ey_(k) = anchors.to(j, 1) - anchors.from(j, 1);
    c_(k) = anchors.weight(j);
    ++k;
  }
}

namespace {

// Points closer than this to an anchor (|p_i − v|² below kCoincident px²) take the anchor's
// target: the limit of f as v → p_i, where w_i is infinite.
constexpr double kCoincident = 1e-18;

// The weight w_i = c_i / ‖p_i − v‖^{2α} [Schaefer §2]: the common exponents inline (no pow),
// any other exponent precomputed with Eigen's vectorised log/exp.
enum class Weight { inverse_d2, inverse_d4, inverse_d, precomputed };

// Weighted sums over the anchors, in coordinates centred on v (p'_i = p_i − v, e_i = q_i − p_i).
struct Sums {
  double W = 0, sx = 0, sy = 0, sex = 0, sey = 0;  // Σ w, Σ w p', Σ w e
  double r2 = 0;                                   // Σ w ‖p'‖²
  double xx = 0, xy = 0, yy = 0;                   // Σ w p'ᵀ p'       (affine)
  double exx = 0, exy = 0, eyx = 0, eyy = 0;       // Σ w p'ᵀ e        (affine)
  double dot = 0, cross = 0;                       // Σ w p'·e, Σ w p' × e (similarity, rigid)
  double min_d2 = 0;                               // min ‖p'‖²
};

// One pass over the anchors with every sum in registers. `#pragma omp simd` (compiled with
// -fopenmp-simd, no OpenMP runtime) lets the compiler vectorise the reductions, which plain
// -O3 may not reorder; it is about twice as fast as one Eigen reduction per sum.
template <Weight kWeight, bool kAffine>
Sums weighted_sums(double vx, double vy, Eigen::Index n, const double* px, const double* py,
                   const double* ex, const double* ey, const double* c, const double* given) {
  double W = 0, sx = 0, sy = 0, sex = 0, sey = 0, r2 = 0, xx = 0, xy = 0, yy = 0, exx = 0, exy = 0,
         eyx = 0, eyy = 0, dot = 0, cross = 0;
  double min_d2 = std::numeric_limits<double>::infinity();
#pragma omp simd reduction(+ : W, sx, sy, sex, sey, r2, xx, xy, yy, exx, exy, eyx, eyy, dot, \
                               cross) reduction(min : min_d2)
  for (Eigen::Index i = 0; i < n; ++i) {
    const double dx = px[i] - vx, dy = py[i] - vy;
    const double d2 = dx * dx + dy * dy;
    min_d2 = d2 < min_d2 ? d2 : min_d2;
    double w;
    if constexpr (kWeight == Weight::inverse_d2)
      w = c[i] / d2;
    else if constexpr (kWeight == Weight::inverse_d4)
      w = c[i] / (d2 * d2);
    else if constexpr (kWeight == Weight::inverse_d)
      w = c[i] / std::sqrt(d2);
    else
      w = given[i];
    const double wx = w * dx, wy = w * dy;
    W += w;
    sx += wx;
    sy += wy;
    sex += w * ex[i];
    sey += w * ey[i];
    if constexpr (kAffine) {
      xx += wx * dx;
      xy += wx * dy;
      yy += wy * dy;
      exx += wx * ex[i];
      exy += wx * ey[i];
      eyx += wy * ex[i];
      eyy += wy * ey[i];
    } else {
      r2 += w * d2;
      dot += wx * ex[i] + wy * ey[i];
      cross += wx * ey[i] - wy * ex[i];
    }
  }
  Sums s;
  s.W = W, s.sx = sx, s.sy = sy, s.sex = sex, s.sey = sey;
  s.r2 = kAffine ? xx + yy : r2;
  s.xx = xx, s.xy = xy, s.yy = yy, s.exx = exx, s.exy = exy, s.eyx = eyx, s.eyy = eyy;
  s.dot = dot, s.cross = cross, s.min_d2 = min_d2;
  return s;
}

template <bool kAffine>
Sums weighted_sums(double vx, double vy, double alpha, const Eigen::ArrayXd& px,
                   const Eigen::ArrayXd& py, const Eigen::ArrayXd& ex, const Eigen::ArrayXd& ey,
                   const Eigen::ArrayXd& c, Eigen::ArrayXd& scratch) {
  const Eigen::Index n = px.size();
  if (alpha == 1.0)
    return weighted_sums<Weight::inverse_d2, kAffine>(vx, vy, n, px.data(), py.data(), ex.data(),
                                                      ey.data(), c.data(), nullptr);
  if (alpha == 2.0)
    return weighted_sums<Weight::inverse_d4, kAffine>(vx, vy, n, px.data(), py.data(), ex.data(),
                                                      ey.data(), c.data(), nullptr);
  if (alpha == 0.5)
    return weighted_sums<Weight::inverse_d, kAffine>(vx, vy, n, px.data(), py.data(), ex.data(),
                                                     ey.data(), c.data(), nullptr);
  scratch = c * (-alpha * ((px - vx).square() + (py - vy).square()).log()).exp();
  return weighted_sums<Weight::precomputed, kAffine>(vx, vy, n, px.data(), py.data(), ex.data(),
                                                     ey.data(), c.data(), scratch.data());
}

// f(v) − v at one point. All sums are taken in coordinates centred on v, so every term
// w_i p'_i p'_iᵀ is bounded by c_i ‖p'_i‖^{2−2α}: no cancellation near an anchor, where w_i is
// huge. With W = Σ w_i, p̄ = Σ w_i p'_i / W (= p* − v) and ē = Σ w_i e_i / W (so q* − v = p̄ + ē):
//   P = Σ w_i p̂_iᵀ p̂_i = Σ w_i p'_iᵀ p'_i − W p̄ᵀ p̄,
//   E = Σ w_i p̂_iᵀ (e_i − ē) = Σ w_i p'_iᵀ e_i − W p̄ᵀ ē,
// and Σ w_i p̂_iᵀ q̂_i = P + E. Each variant's f(v) = (v − p*) M + q* becomes, at v' = 0,
//   f(v) − v = ē − p̄ (M − I).
Eigen::Vector2d mls_at(double vx, double vy, const MlsOptions& o, const Eigen::ArrayXd& px,
                       const Eigen::ArrayXd& py, const Eigen::ArrayXd& ex, const Eigen::ArrayXd& ey,
                       const Eigen::ArrayXd& c, Eigen::ArrayXd& scratch) {
  const bool affine = o.transform == MlsTransform::affine;
  const Sums S = affine ? weighted_sums<true>(vx, vy, o.alpha, px, py, ex, ey, c, scratch)
                        : weighted_sums<false>(vx, vy, o.alpha, px, py, ex, ey, c, scratch);
  if (S.min_d2 <= kCoincident) {
    // v is on an anchor (or on several at one position): the weighted mean of their targets.
    const Eigen::ArrayXd on =
        (((px - vx).square() + (py - vy).square()) <= kCoincident).cast<double>() * c;
    const double total = on.sum();
    return Eigen::Vector2d((on * (px - vx + ex)).sum() / total,
                           (on * (py - vy + ey)).sum() / total);
  }
  const double W = S.W;
  const double pbx = S.sx / W, pby = S.sy / W;    // p* − v
  const double ebx = S.sex / W, eby = S.sey / W;  // q* − p*

  // μ_s = tr P = Σ w ‖p̂‖² (§2.2). When it vanishes against Σ w ‖p'‖² (all weight on one
  // position: a single anchor, or v far from a tight cluster) P and E are rounding noise and no
  // linear part is determined: l_v is the translation q* − p*, M = I.
  const double mu = S.r2 - W * (pbx * pbx + pby * pby);
  if (!(mu > 1e-10 * S.r2)) return Eigen::Vector2d(ebx, eby);

  Eigen::Matrix2d MmI;  // M − I
  if (o.transform == MlsTransform::affine) {
    // §2.1: M = P⁻¹ (P + E), so M − I = P⁻¹ E.
    Eigen::Matrix2d P, E;
    P(0, 0) = S.xx - W * pbx * pbx;
    P(0, 1) = S.xy - W * pbx * pby;
    P(1, 1) = S.yy - W * pby * pby;
    P(1, 0) = P(0, 1);
    E(0, 0) = S.exx - W * pbx * ebx;
    E(0, 1) = S.exy - W * pbx * eby;
    E(1, 0) = S.eyx - W * pby * ebx;
    E(1, 1) = S.eyy - W * pby * eby;
    // P is singular when the anchors are collinear: a ridge of 1e-13 tr P pulls the
    // undetermined part of M towards I (no local shear or scale across the line) instead of
    // dividing by zero, and changes a well-posed M by a relative 1e-13 × cond(P).
    const double ridge = 1e-13 * mu;
    P(0, 0) += ridge;
    P(1, 1) += ridge;
    const double det = P(0, 0) * P(1, 1) - P(0, 1) * P(0, 1);
    // 2 × 2 solve P X = E by Cramer's rule (P symmetric positive definite after the ridge).
    MmI(0, 0) = (P(1, 1) * E(0, 0) - P(0, 1) * E(1, 0)) / det;
    MmI(0, 1) = (P(1, 1) * E(0, 1) - P(0, 1) * E(1, 1)) / det;
    MmI(1, 0) = (P(0, 0) * E(1, 0) - P(0, 1) * E(0, 0)) / det;
    MmI(1, 1) = (P(0, 0) * E(1, 1) - P(0, 1) * E(0, 1)) / det;
  } else {
    // §2.2–2.3: M = [[a, b], [−b, a]] with μ_s a = Σ w p̂·q̂ = μ_s + tr E and
    // μ_s b = Σ w (p̂ × q̂) = E_xy − E_yx (p̂ × p̂ = 0).
    const double trE = S.dot - W * (pbx * ebx + pby * eby);
    const double crossE = S.cross - W * (pbx * eby - pby * ebx);
    double am1 = 0, b = 0;  // a − 1 and b
    if (o.transform == MlsTransform::similarity) {
      am1 = trE / mu;
      b = crossE / mu;
    } else {
      // Rigid (§2.3): the rotation of (μ_s + tr E, E_xy − E_yx), the scale divided out; none
      // when that vector vanishes.
      const double A = mu + trE;
      const double r = std::hypot(A, crossE);
      if (r > 0) {
        am1 = A / r - 1;
        b = crossE / r;
      }
    }
    MmI << am1, b, -b, am1;
  }
  // f(v) − v = ē − p̄ (M − I), p̄ and ē row vectors.
  return Eigen::Vector2d(ebx - (pbx * MmI(0, 0) + pby * MmI(1, 0)),
                         eby - (pbx * MmI(0, 1) + pby * MmI(1, 1)));
}

}  // namespace

Eigen::MatrixX2d MlsField::evaluate(const Eigen::MatrixX2d& points) const {
  Eigen::MatrixX2d out = Eigen::MatrixX2d::Zero(points.rows(), 2);
  if (px_.size() == 0) return out;
  Eigen::ArrayXd s;
  for (Eigen::Index k = 0; k < points.rows(); ++k)
    out.row(k) =
        mls_at(points(k, 0), points(k, 1), options_, px_, py_, ex_, ey_, c_, s).transpose();
  return out;
}

Eigen::Vector2d MlsField::evaluate(const Eigen::Vector2d& point) const {
  if (px_.size() == 0) return Eigen::Vector2d::Zero();
  Eigen::ArrayXd s;
  return mls_at(point.x(), point.y(), options_, px_, py_, ex_, ey_, c_, s);
}

cv::Mat MlsField::displacement_on_grid(cv::Size size, int step) const {
  CHARANIM_ASSERT(size.width > 0 && size.height > 0 && step >= 0);
  return displacement_on_lattice(size, step == 0 ? options_.step : step,
                                 [this](const Eigen::MatrixX2d& p) { return evaluate(p); });
}

}  // namespace charanim
