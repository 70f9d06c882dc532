#include "charanim/regression/erbf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <opencv2/core/utility.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> ErbfOptions::validate() const {
  return first_problem({check_range("kernels", kernels, 0, 1000),
                        check_range("ridge", ridge, 0.0, 1e6),
                        check_range("sigma_scale", sigma_scale, 0.01, 100.0)});
}

ErbfField::ErbfField(std::vector<EllipticKernel> kernels, Eigen::MatrixX2d weights,
                     Eigen::Matrix2d linear, Eigen::Vector2d offset)
    : kernels_(std::move(kernels)),
      weights_(std::move(weights)),
      linear_(linear),
      offset_(offset) {
  CHARANIM_ASSERT(static_cast<Eigen::Index>(kernels_.size()) == weights_.rows());
}

Eigen::Vector2d ErbfField::evaluate(const Eigen::Vector2d& u) const {
  Eigen::Vector2d f = linear_ * u + offset_;
  for (std::size_t i = 0; i < kernels_.size(); ++i) {
    f += kernels_[i](u) * weights_.row(static_cast<Eigen::Index>(i)).transpose();
  }
  return f;
}

Eigen::MatrixX2d ErbfField::evaluate(const Eigen::MatrixX2d& points) const {
  Eigen::MatrixX2d out(points.rows(), 2);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    out.row(i) = evaluate(Eigen::Vector2d(points.row(i).transpose())).transpose();
  }
  return out;
}

cv::Mat ErbfField::displacement_on_grid(cv::Size size, int step) const {
  CHARANIM_ASSERT(size.width > 0 && size.height > 0 && step >= 1);
  const int gw = (size.width - 1 + step - 1) / step + 1;
  const int gh = (size.height - 1 + step - 1) / step + 1;
  cv::Mat lattice(gh, gw, CV_32FC2);
  cv::parallel_for_(cv::Range(0, gh), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      for (int i = 0; i < gw; ++i) {
        const Eigen::Vector2d f = evaluate(Eigen::Vector2d(i * step, j * step));
        lattice.at<cv::Vec2f>(j, i) = cv::Vec2f(static_cast<float>(f.x()), static_cast<float>(f.y()));
      }
    }
  });
  cv::Mat field(size, CV_32FC2);
  const float inv = 1.0f / static_cast<float>(step);
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float gy = y * inv;
      const int j0 = std::min(static_cast<int>(gy), gh - 2 < 0 ? 0 : gh - 2);
      const int j1 = std::min(j0 + 1, gh - 1);
      const float fy = gy - j0;
      const cv::Vec2f* r0 = lattice.ptr<cv::Vec2f>(j0);
      const cv::Vec2f* r1 = lattice.ptr<cv::Vec2f>(j1);
      cv::Vec2f* out = field.ptr<cv::Vec2f>(y);
      for (int x = 0; x < size.width; ++x) {
        const float gx = x * inv;
        const int i0 = std::min(static_cast<int>(gx), gw - 2 < 0 ? 0 : gw - 2);
        const int i1 = std::min(i0 + 1, gw - 1);
        const float fx = gx - i0;
        out[x] = (r0[i0] * (1 - fx) + r0[i1] * fx) * (1 - fy) + (r1[i0] * (1 - fx) + r1[i1] * fx) * fy;
      }
    }
  });
  return field;
}

double fit_rms(const ErbfField& field, const Anchors& anchors) {
  if (anchors.empty()) return 0;
  const Eigen::MatrixX2d r = field.evaluate(anchors.from) - anchors.displacement();
  return std::sqrt(r.squaredNorm() / static_cast<double>(anchors.size()));
}

namespace {

// Weighted least squares for the affine part: d ≈ [x y 1] β (β is 3 × 2).
void fit_affine(const Anchors& anchors, Eigen::Matrix2d* linear, Eigen::Vector2d* offset) {
  const Eigen::Index n = anchors.size();
  Eigen::MatrixXd design(n, 3);
  design.leftCols(2) = anchors.from;
  design.col(2).setOnes();
  const Eigen::VectorXd sw = anchors.weight.cwiseSqrt();
  const Eigen::MatrixXd a = sw.asDiagonal() * design;
  const Eigen::MatrixXd b = sw.asDiagonal() * anchors.displacement();
  // Column-pivoting QR copes with anchors on one line (rank-deficient design).
  const Eigen::MatrixXd beta = a.colPivHouseholderQr().solve(b);
  *linear = beta.topRows(2).transpose();
  *offset = beta.row(2).transpose();
}

}  // namespace

ErbfField fit_erbf(const Anchors& anchors, const ErbfOptions& options, FitSummary* summary) {
  ensure_valid(options);
  const Eigen::Index n = anchors.size();
  if (n == 0) throw Error(ErrorCode::nothing_to_animate, "no anchors to fit");
  if (!anchors.from.allFinite() || !anchors.to.allFinite() || !anchors.weight.allFinite() ||
      (anchors.weight.array() < 0).any()) {
    throw Error(ErrorCode::nothing_to_animate, "anchors are not finite or have negative weights");
  }

  Eigen::Matrix2d linear;
  Eigen::Vector2d offset;
  fit_affine(anchors, &linear, &offset);
  const Eigen::MatrixX2d residual =
      anchors.displacement() - ((anchors.from * linear.transpose()).rowwise() + offset.transpose());

  // Kernel centres: the anchor with the largest affine residual first, then farthest points.
  const int m = static_cast<int>(std::min<Eigen::Index>(options.kernels, n));
  std::vector<EllipticKernel> kernels;
  std::vector<double> nearest(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  Eigen::Index next = 0;
  residual.rowwise().squaredNorm().maxCoeff(&next);
  for (int k = 0; k < m; ++k) {
    EllipticKernel kernel;
    kernel.center = anchors.from.row(next).transpose();
    kernels.push_back(kernel);
    for (Eigen::Index i = 0; i < n; ++i) {
      nearest[static_cast<std::size_t>(i)] = std::min(
          nearest[static_cast<std::size_t>(i)], (anchors.from.row(i) - anchors.from.row(next)).norm());
    }
    next = std::max_element(nearest.begin(), nearest.end()) - nearest.begin();
  }
  // Common scale: the median distance from a centre to its nearest other centre.
  if (m > 0) {
    std::vector<double> spacing;
    for (int i = 0; i < m; ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (int j = 0; j < m; ++j)
        if (i != j) best = std::min(best, (kernels[i].center - kernels[j].center).norm());
      if (std::isfinite(best) && best > 0) spacing.push_back(best);
    }
    double sigma = 1.0;
    if (!spacing.empty()) {
      std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
      sigma = spacing[spacing.size() / 2];
    }
    for (auto& k : kernels) k.sigma = std::max(1.0, sigma * options.sigma_scale);
  }

  // Eq. 8 with a ridge: (Kᵀ W K + λ I) A = Kᵀ W (F − P), solved by Cholesky (LDLᵀ).
  Eigen::MatrixX2d weights(m, 2);
  if (m > 0) {
    Eigen::MatrixXd k(n, m);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) k(i, j) = kernels[j](anchors.from.row(i).transpose());
    const Eigen::MatrixXd kw = anchors.weight.asDiagonal() * k;
    Eigen::MatrixXd normal = k.transpose() * kw;
    const double lambda = options.ridge * std::max(1e-12, normal.trace() / m);
    normal.diagonal().array() += lambda;
    weights = normal.ldlt().solve(kw.transpose() * residual);
  }
  ErbfField field(std::move(kernels), weights, linear, offset);

  if (summary) {
    const Eigen::MatrixX2d r = field.evaluate(anchors.from) - anchors.displacement();
    summary->method = "rbf";
    summary->kernels = m;
    summary->converged = true;
    summary->iterations = 0;
    summary->initial_cost = 0.5 * (anchors.weight.asDiagonal() * residual.rowwise().squaredNorm()).sum();
    summary->final_cost = 0.5 * (anchors.weight.asDiagonal() * r.rowwise().squaredNorm()).sum();
    summary->rms_px = std::sqrt(r.squaredNorm() / static_cast<double>(n));
    summary->message = "linear least squares with circular kernels (no non-linear refinement)";
  }
  return field;
}

}  // namespace charanim
