// Thin-plate spline fit and evaluation; see warp/tps.hpp for the system solved.
#include "charanim/warp/tps.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/warp/lattice_field.hpp"

namespace charanim {

std::optional<std::string> TpsOptions::validate() const {
  return first_problem({check_range("tps smoothing", smoothing, 0.0, 1e6),
                        check_range("tps merge_distance", merge_distance, 0.0, 1000.0),
                        check_range("tps max_anchors", max_anchors, 3, 20000),
                        check_range("tps step", step, 1, 256)});
}

namespace {

// U(r) = r² log r written with d2 = r²: ½ d2 log d2, and U(0) = 0 (the max() keeps log finite;
// 0 · log(1e-300) = 0).
template <class Array>
auto tps_kernel(const Array& d2) {
  return 0.5 * d2 * d2.max(1e-300).log();
}

struct Cluster {
  double sx = 0, sy = 0, dx = 0, dy = 0, c = 0;  // Σ c p, Σ c d, Σ c
  double seed_x = 0, seed_y = 0;                 // the first member's position
};

// Greedy merge in input order: an anchor joins the first earlier cluster whose first member is
// closer than `radius` (found through a hash grid of cell `radius`), else starts a new one.
// radius = 0 merges exact duplicates only.
std::vector<Cluster> merge_anchors(const Eigen::MatrixX2d& p, const Eigen::MatrixX2d& d,
                                   const Eigen::VectorXd& c, double radius) {
  std::vector<Cluster> clusters;
  clusters.reserve(static_cast<std::size_t>(p.rows()));
  auto add = [&](std::size_t k, Eigen::Index j) {
    Cluster& cl = clusters[k];
    cl.sx += c(j) * p(j, 0);
    cl.sy += c(j) * p(j, 1);
    cl.dx += c(j) * d(j, 0);
    cl.dy += c(j) * d(j, 1);
    cl.c += c(j);
  };
  auto open = [&](Eigen::Index j) {
    Cluster cl;
    cl.seed_x = p(j, 0);
    cl.seed_y = p(j, 1);
    clusters.push_back(cl);
    add(clusters.size() - 1, j);
    return clusters.size() - 1;
  };
  if (radius <= 0) {
    std::map<std::pair<double, double>, std::size_t> at;
    for (Eigen::Index j = 0; j < p.rows(); ++j) {
      const auto key = std::make_pair(p(j, 0), p(j, 1));
      const auto it = at.find(key);
      if (it != at.end())
        add(it->second, j);
      else
        at.emplace(key, open(j));
    }
    return clusters;
  }
  auto cell_key = [](std::int64_t cx, std::int64_t cy) {
    return (static_cast<std::uint64_t>(cx) << 32) ^ static_cast<std::uint64_t>(cy & 0xffffffff);
  };
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
  const double r2 = radius * radius;
  for (Eigen::Index j = 0; j < p.rows(); ++j) {
    const auto cx = static_cast<std::int64_t>(std::floor(p(j, 0) / radius));
    const auto cy = static_cast<std::int64_t>(std::floor(p(j, 1) / radius));
    std::size_t found = clusters.size();
    for (std::int64_t oy = -1; oy <= 1 && found == clusters.size(); ++oy)
      for (std::int64_t ox = -1; ox <= 1 && found == clusters.size(); ++ox) {
        const auto it = grid.find(cell_key(cx + ox, cy + oy));
        if (it == grid.end()) continue;
        for (std::size_t k : it->second) {
          const double ex = clusters[k].seed_x - p(j, 0), ey = clusters[k].seed_y - p(j, 1);
          if (ex * ex + ey * ey < r2) {
            found = k;
            break;
          }
        }
      }
    if (found < clusters.size())
      add(found, j);
    else
      grid[cell_key(cx, cy)].push_back(open(j));
  }
  return clusters;
}

// Anchors with weight > 0: positions p, displacements d, weights c.
struct Usable {
  Eigen::MatrixX2d p, d;
  Eigen::VectorXd c;
};

Usable usable_anchors(const Anchors& anchors) {
  const Eigen::Index given = anchors.size();
  CHARANIM_ASSERT(anchors.to.rows() == given && anchors.weight.size() == given);
  if (!anchors.from.allFinite() || !anchors.to.allFinite() || !anchors.weight.allFinite())
    throw Error(ErrorCode::nothing_to_animate,
                "anchors contain NaN or infinite coordinates or weights: cannot fit a field");
  std::vector<Eigen::Index> rows;
  for (Eigen::Index j = 0; j < given; ++j)
    if (anchors.weight(j) > 0) rows.push_back(j);
  if (rows.empty())
    throw Error(ErrorCode::nothing_to_animate,
                "no anchors with weight > 0 to fit a thin-plate spline to");
  const auto kept = static_cast<Eigen::Index>(rows.size());
  Usable a{Eigen::MatrixX2d(kept, 2), Eigen::MatrixX2d(kept, 2), Eigen::VectorXd(kept)};
  for (Eigen::Index k = 0; k < kept; ++k) {
    const Eigen::Index j = rows[static_cast<std::size_t>(k)];
    a.p.row(k) = anchors.from.row(j);
    a.d.row(k) = anchors.to.row(j) - anchors.from.row(j);
    a.c(k) = anchors.weight(j);
  }
  return a;
}

// At most `limit` of the merged anchors, evenly spaced in input order: positions u,
// displacements d, weights c.
Usable spread_centres(const std::vector<Cluster>& clusters, int limit, std::ostringstream& message) {
  const auto m_all = static_cast<Eigen::Index>(clusters.size());
  const Eigen::Index n = std::min<Eigen::Index>(m_all, limit);
  if (n < m_all)
    message << "fitted on " << n << " of " << m_all
            << " anchors (evenly spaced in input order; the O(n^3) fit is limited to max_anchors = "
            << limit << "); ";
  Usable out{Eigen::MatrixX2d(n, 2), Eigen::MatrixX2d(n, 2), Eigen::VectorXd(n)};
  for (Eigen::Index i = 0; i < n; ++i) {
    const Cluster& cl = clusters[static_cast<std::size_t>(i * m_all / n)];
    out.p(i, 0) = cl.sx / cl.c;
    out.p(i, 1) = cl.sy / cl.c;
    out.d(i, 0) = cl.dx / cl.c;
    out.d(i, 1) = cl.dy / cl.c;
    out.c(i) = cl.c;
  }
  return out;
}

// A = K + λ C⁻¹ over the (normalised) centres u.
Eigen::MatrixXd bending_matrix(const Eigen::MatrixX2d& u, const Eigen::VectorXd& cc, double smoothing) {
  const Eigen::Index n = u.rows();
  Eigen::MatrixXd A(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::ArrayXd d2 =
        (u.col(0).array() - u(j, 0)).square() + (u.col(1).array() - u(j, 1)).square();
    A.col(j) = tps_kernel(d2).matrix();
  }
  if (smoothing > 0) A.diagonal().array() += smoothing / cc.array();
  return A;
}

// The kernel weights w = Q₂ γ with Q₂ᵀ A Q₂ γ = Q₂ᵀ d, Q₂ spanning the complement of P's r
// columns (Cholesky, LDLT where that fails: `cholesky` false).
Eigen::MatrixXd constrained_weights(const Eigen::MatrixXd& A, const Eigen::MatrixX2d& dd,
                                    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr,
                                    bool& cholesky, std::ostringstream& message) {
  const Eigen::Index n = A.rows(), r = qr.rank();
  // Qᵀ A Q (A symmetric: Qᵀ (Qᵀ A)ᵀ), its trailing block is Q₂ᵀ A Q₂.
  Eigen::MatrixXd B = A;
  B.applyOnTheLeft(qr.householderQ().adjoint());
  B.transposeInPlace();
  B.applyOnTheLeft(qr.householderQ().adjoint());
  Eigen::MatrixXd rhs = dd;
  rhs.applyOnTheLeft(qr.householderQ().adjoint());

  Eigen::MatrixXd coeff = Eigen::MatrixXd::Zero(n, 2);  // Qᵀ w = [0; γ]
  cholesky = true;
  if (n > r) {
    const Eigen::MatrixXd S = B.bottomRightCorner(n - r, n - r);
    Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (llt.info() == Eigen::Success) {
      coeff.bottomRows(n - r) = llt.solve(rhs.bottomRows(n - r));
    } else {
      cholesky = false;
      message << "Cholesky failed (anchors nearly coincide), solved by LDLT; ";
      coeff.bottomRows(n - r) = S.ldlt().solve(rhs.bottomRows(n - r));
    }
  }
  coeff.applyOnTheLeft(qr.householderQ());  // w = Q [0; γ]
  return coeff;
}

}  // namespace

TpsField fit_tps(const Anchors& anchors, const TpsOptions& options, TpsSummary* summary) {
  ensure_valid(options);
  const Usable a = usable_anchors(anchors);
  const Eigen::Index kept = a.p.rows();
  std::ostringstream message;
  const std::vector<Cluster> clusters = merge_anchors(a.p, a.d, a.c, options.merge_distance);
  const auto merged = kept - static_cast<Eigen::Index>(clusters.size());
  if (merged > 0)
    message << merged << " anchors closer than " << options.merge_distance
            << " px merged into a neighbour; ";
  Usable centres = spread_centres(clusters, options.max_anchors, message);
  Eigen::MatrixX2d& u = centres.p;
  const Eigen::MatrixX2d& dd = centres.d;
  Eigen::VectorXd& cc = centres.c;
  const Eigen::Index n = u.rows();

  // Unit extent, weights of mean 1.
  TpsField field;
  field.step_ = options.step;
  field.origin_ = u.colwise().mean().transpose();
  u.rowwise() -= field.origin_.transpose();
  const double extent = u.cwiseAbs().maxCoeff();
  field.scale_ = extent > 1e-12 ? extent : 1.0;
  u /= field.scale_;
  cc /= cc.mean();
  const Eigen::MatrixXd A = bending_matrix(u, cc, options.smoothing);

  // P = [1 x y]; its rank (3, or fewer for one point or collinear anchors).
  Eigen::MatrixXd P(n, 3);
  P.col(0).setOnes();
  P.rightCols(2) = u;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(P);
  qr.setThreshold(1e-9);
  const Eigen::Index r = qr.rank();
  bool cholesky = true;
  field.w_ = constrained_weights(A, dd, qr, cholesky, message);

  // Affine part: P a = d − A w, minimum-norm when P is rank deficient.
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
  cod.setThreshold(1e-9);
  cod.compute(P);
  field.affine_ = cod.solve(dd - A * field.w_);
  field.centres_ = u;
  if (r < 3) message << "affine part of rank " << r << " (one point or collinear anchors); ";

  if (summary) {
    summary->anchors = kept;
    summary->centres = n;
    summary->merged = merged;
    summary->cholesky = cholesky;
    summary->message = message.str();
    if (!summary->message.empty()) summary->message.resize(summary->message.size() - 2);
  }
  return field;
}

Eigen::MatrixX2d TpsField::evaluate(const Eigen::MatrixX2d& points) const {
  const Eigen::Index n = points.rows(), m = centres_.rows();
  Eigen::MatrixX2d out(n, 2);
  if (m == 0) {
    out.setZero();
    return out;
  }
  // Blocks of 16 points against all centres: the m × 16 kernel block stays in cache.
  constexpr Eigen::Index kBlock = 16;
  Eigen::ArrayXXd d2(m, kBlock);
  for (Eigen::Index b = 0; b < n; b += kBlock) {
    const Eigen::Index len = std::min(kBlock, n - b);
    Eigen::MatrixX2d q = (points.middleRows(b, len).rowwise() - origin_.transpose()) / scale_;
    for (Eigen::Index k = 0; k < len; ++k)
      d2.col(k) = (centres_.col(0).array() - q(k, 0)).square() +
                  (centres_.col(1).array() - q(k, 1)).square();
    const Eigen::MatrixXd U = tps_kernel(d2.leftCols(len)).matrix();
    out.middleRows(b, len) = U.transpose() * w_;
    out.middleRows(b, len).rowwise() += affine_.row(0);
    out.middleRows(b, len) += q * affine_.bottomRows(2);
  }
  return out;
}

Eigen::Vector2d TpsField::evaluate(const Eigen::Vector2d& point) const {
  return evaluate(Eigen::MatrixX2d(point.transpose())).row(0).transpose();
}

cv::Mat TpsField::displacement_on_grid(cv::Size size, int step) const {
  CHARANIM_ASSERT(size.width > 0 && size.height > 0 && step >= 0);
  return displacement_on_lattice(size, step == 0 ? step_ : step,
                                 [this](const Eigen::MatrixX2d& p) { return evaluate(p); });
}

}  // namespace charanim
