// The fitted field as a value: evaluation at points, exact and lattice-interpolated images.
// The fit itself is in erbf_fit.cpp.
#include <algorithm>
#include <cmath>

#include <opencv2/core/utility.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/regression/erbf.hpp"

#include "charanim/core/lattice.hpp"

namespace charanim {

const char* to_string(KernelShape shape) {
  return shape == KernelShape::elliptic ? "erbf" : "rbf";
}

const char* to_string(RobustLoss loss) { return enum_name(loss); }

ErbfOptions ErbfOptions::fast() {
  ErbfOptions o;
  o.circular_start = true;
  o.elliptic_start = false;
  o.refine_anchors = 300;
  o.max_iterations = 10;
  o.variable_projection = true;
  return o;
}

std::optional<std::string> ErbfOptions::validate() const {
  if (auto p = first_problem({check_range("kernels", kernels, 0, 1000),
                              check_range("ridge", ridge, 0.0, 1e6),
                              check_range("max_iterations", max_iterations, 0, 10000),
                              check_range("refine_anchors", refine_anchors, 0, 100000000),
                              check_range("loss_scale", loss_scale, 1e-6, 1e6)}))
    return p;
  if (!elliptic_start && !circular_start)
    return std::string("elliptic_start and circular_start cannot both be off");
  return std::nullopt;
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
  // Eq. 3–5, one kernel at a time over all points (Eigen's vectorised exp).
  Eigen::MatrixX2d out = (points * linear_.transpose()).rowwise() + offset_.transpose();
  for (std::size_t i = 0; i < kernels_.size(); ++i) {
    const EllipticKernel& k = kernels_[i];
    const double c = std::cos(k.theta), s = std::sin(k.theta);
    const Eigen::ArrayXd dx = points.col(0).array() - k.center.x();
    const Eigen::ArrayXd dy = points.col(1).array() - k.center.y();
    const Eigen::ArrayXd p = (c * dx + s * dy) / (k.aspect * k.sigma);
    const Eigen::ArrayXd q = (-s * dx + c * dy) * (k.aspect / k.sigma);
    const Eigen::ArrayXd v = (-0.5 * (p * p + q * q)).exp();
    const auto row = static_cast<Eigen::Index>(i);
    out.col(0).array() += weights_(row, 0) * v;
    out.col(1).array() += weights_(row, 1) * v;
  }
  return out;
}

Eigen::Matrix2d ErbfField::jacobian(const Eigen::Vector2d& u) const {
  Eigen::Matrix2d j = linear_;
  for (std::size_t i = 0; i < kernels_.size(); ++i) {
    j += weights_.row(static_cast<Eigen::Index>(i)).transpose() *
         kernel_gradient(kernels_[i], u).transpose();
  }
  return j;
}

double ErbfField::interpolation_error_bound(int step) const {
  // Bilinear interpolation on an h × h cell errs by at most h²/8 (‖f_xx‖∞ + ‖f_yy‖∞); each
  // second derivative of α_ic k_i is bounded by |α_ic| · curvature_bound().
  double worst = 0;
  for (int c = 0; c < 2; ++c) {
    double sum = 0;
    for (std::size_t i = 0; i < kernels_.size(); ++i)
      sum += std::abs(weights_(static_cast<Eigen::Index>(i), c)) * kernels_[i].curvature_bound();
    worst = std::max(worst, sum);
  }
  const double h = step;
  return h * h / 8.0 * 2.0 * worst;
}

cv::Mat ErbfField::displacement_exact(cv::Size size) const {
  CHARANIM_ASSERT(size.width > 0 && size.height > 0);
  cv::Mat field(size, CV_32FC2);
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    Eigen::MatrixX2d points(size.width, 2);
    for (int x = 0; x < size.width; ++x) points(x, 0) = x;
    for (int y = rows.start; y < rows.end; ++y) {
      points.col(1).setConstant(y);
      const Eigen::MatrixX2d f = evaluate(points);
      cv::Vec2f* out = field.ptr<cv::Vec2f>(y);
      for (int x = 0; x < size.width; ++x)
        out[x] = cv::Vec2f(static_cast<float>(f(x, 0)), static_cast<float>(f(x, 1)));
    }
  });
  return field;
}

namespace {

// Kernels are dropped where k < exp(−½ r²) = 2.3e-11 (r = 7): far below any pixel error.
constexpr double kTruncationRadius = 7.0;

// Adds α_i k_i(x_l, y) for the lattice x_l = l·h, l = 0 … n−1, of one lattice row, by the
// exact recurrence of a Gaussian along a line: with g(l) = exp(A t² + B t + C), t = l·h − v_x,
// g(l+1)/g(l) = exp(A h (2t + h) + B h) and that ratio itself changes by exp(2 A h²) per step,
// so a row costs two exp() per kernel instead of one per point. Only the stretch of the row
// where the exponent is ≥ −½ r² is visited.
void add_kernel_row(const EllipticKernel& k, const Eigen::RowVector2d& alpha, double y, double h,
                    int n, double* fx, double* fy) {
  const Eigen::Matrix2d q = k.precision();
  const double ty = y - k.center.y();
  const double a = -0.5 * q(0, 0), b = -q(0, 1) * ty, c = -0.5 * q(1, 1) * ty * ty;
  const double floor_exp = -0.5 * kTruncationRadius * kTruncationRadius;
  // a t² + b t + c ≥ floor_exp  ⇔  t in [t0, t1] (a < 0).
  const double disc = b * b - 4 * a * (c - floor_exp);
  if (disc <= 0) return;
  const double root = std::sqrt(disc);
  const double t0 = (-b + root) / (2 * a), t1 = (-b - root) / (2 * a);
  const double lo = std::min(t0, t1) + k.center.x(), hi = std::max(t0, t1) + k.center.x();
  const int l0 = std::max(0, static_cast<int>(std::ceil(lo / h)));
  const int l1 = std::min(n - 1, static_cast<int>(std::floor(hi / h)));
  if (l0 > l1) return;
  double t = l0 * h - k.center.x();
  double g = std::exp(a * t * t + b * t + c);
  double ratio = std::exp(a * h * (2 * t + h) + b * h);
  const double ratio_step = std::exp(2 * a * h * h);
  const double ax = alpha(0), ay = alpha(1);
  for (int l = l0; l <= l1; ++l) {
    fx[l] += ax * g;
    fy[l] += ay * g;
    g *= ratio;
    ratio *= ratio_step;
  }
}

}  // namespace

cv::Mat ErbfField::displacement_on_grid(cv::Size size, int step) const {
  CHARANIM_ASSERT(size.width > 0 && size.height > 0 && step >= 0);
  if (step == 0) {
    step = 8;
    while (step > 1 && interpolation_error_bound(step) > 0.02) --step;
  }
  const int gw = lattice_points(size.width, step);
  const int gh = lattice_points(size.height, step);
  const double h = step;

  // 1. Exact F on the lattice (x, y) = (i·step, j·step).
  cv::Mat lattice(gh, gw, CV_32FC2);
  cv::parallel_for_(cv::Range(0, gh), [&](const cv::Range& rows) {
    std::vector<double> fx(static_cast<std::size_t>(gw)), fy(static_cast<std::size_t>(gw));
    for (int j = rows.start; j < rows.end; ++j) {
      const double y = j * h;
      for (int i = 0; i < gw; ++i) {  // the affine part P(u) = M u + ε (Eq. 5)
        const double x = i * h;
        fx[i] = linear_(0, 0) * x + linear_(0, 1) * y + offset_(0);
        fy[i] = linear_(1, 0) * x + linear_(1, 1) * y + offset_(1);
      }
      for (std::size_t k = 0; k < kernels_.size(); ++k)  // the radial part R(u) (Eq. 4)
        add_kernel_row(kernels_[k], weights_.row(static_cast<Eigen::Index>(k)), y, h, gw,
                       fx.data(), fy.data());
      cv::Vec2f* out = lattice.ptr<cv::Vec2f>(j);
      for (int i = 0; i < gw; ++i)
        out[i] = cv::Vec2f(static_cast<float>(fx[i]), static_cast<float>(fy[i]));
    }
  });
  // 2. Bilinear in between.
  return interpolate_lattice(lattice, step, size);
}

double fit_rms(const ErbfField& field, const Anchors& anchors) {
  if (anchors.empty()) return 0;
  const Eigen::MatrixX2d r = field.evaluate(anchors.from) - anchors.displacement();
  return std::sqrt(r.squaredNorm() / static_cast<double>(anchors.size()));
}

}  // namespace charanim
