#include "charanim/regression/loess.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>
#include <opencv2/core/utility.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/core/sampling.hpp"

namespace charanim {

std::optional<std::string> LoessOptions::validate() const {
  return first_problem({check_range("LOESS grid", grid, 3, 1000),
                        check_range("LOESS bandwidth", bandwidth, 0.1, 100.0),
                        check_range("LOESS prior weight", prior_weight, 0.0, 1e6)});
}

namespace {

// Samples farther than kCutoff · k from a vertex are ignored: their Gaussian weight is < 1.2 %.
constexpr double kCutoff = 3.0;
// Σ_xx counts as near singular below this eigenvalue, × k²: samples spread less than about a
// quarter of the bandwidth across do not determine a slope.
constexpr double kRidge = 0.05;
// The grid covers the region grown by this fraction per side, so that the blend into the shape
// field happens outside the moving part.
constexpr double kMargin = 0.1;

// Weighted sums of one vertex's neighbourhood (Eq. 13–16 before the division by n = Σ w).
struct Moments {
  double w = 0;
  Eigen::Vector2d sx = Eigen::Vector2d::Zero(), sd = Eigen::Vector2d::Zero();
  Eigen::Matrix2d sxx = Eigen::Matrix2d::Zero(), sdx = Eigen::Matrix2d::Zero();

  void add(const Eigen::Vector2d& x, const Eigen::Vector2d& d, double weight) {
    w += weight;
    sx += weight * x;
    sd += weight * d;
    sxx += weight * x * x.transpose();
    sdx += weight * d * x.transpose();
  }
};

// The closed form of Eq. 17 from the moments, with x measured from x0 (better conditioned).
// Where Σ_xx is near singular, the slope is a generalised ridge estimate that leans on the shape
// field's own slope J: B = (Σ_dx + λJ)(Σ_xx + λI)⁻¹, λ = ridge·k² − (smallest eigenvalue of
// Σ_xx) > 0; a well-spread neighbourhood (λ ≤ 0) is the plain closed form.
Eigen::Vector2d solve(const Moments& m, const Eigen::Vector2d& prior, const Eigen::Matrix2d& slope,
                      double k, const LoessOptions& options, bool* regularised) {
  if (regularised) *regularised = false;
  if (m.w <= 0) return prior;
  const Eigen::Vector2d mu_x = m.sx / m.w;  // Eq. 13 (relative to x0)
  const Eigen::Vector2d mu_d = m.sd / m.w;  // Eq. 14, for d = y − x
  const Eigen::Matrix2d cxx = m.sxx / m.w - mu_x * mu_x.transpose();  // Eq. 15
  const Eigen::Matrix2d cdx = m.sdx / m.w - mu_d * mu_x.transpose();  // Eq. 16
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cxx);
  const double lambda = kRidge * k * k - eig.eigenvalues().minCoeff();
  Eigen::Matrix2d b;
  if (lambda > 0) {
    if (regularised) *regularised = true;
    b = (cdx + lambda * slope) * (cxx + lambda * Eigen::Matrix2d::Identity()).inverse();
  } else {
    b = cdx * cxx.inverse();  // 2 × 2, well conditioned here
  }
  const Eigen::Vector2d local = mu_d + b * (-mu_x);  // Eq. 17 at x0 (= 0 in these coordinates)
  // The shape field as `prior_weight` pseudo-samples at the vertex.
  return (m.w * local + options.prior_weight * prior) / (m.w + options.prior_weight);
}

// Samples bucketed by square cells, so that a vertex only visits the samples near it.
class Buckets {
 public:
  Buckets(const Eigen::MatrixX2d& points, double cell) : cell_(cell) {
    if (points.rows() == 0) return;
    lo_ = points.colwise().minCoeff().transpose();
    const Eigen::Vector2d hi = points.colwise().maxCoeff().transpose();
    nx_ = static_cast<int>((hi.x() - lo_.x()) / cell_) + 1;
    ny_ = static_cast<int>((hi.y() - lo_.y()) / cell_) + 1;
    start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    std::vector<int> cell_of(points.rows());
    for (Eigen::Index i = 0; i < points.rows(); ++i) {
      const int cx = std::clamp(static_cast<int>((points(i, 0) - lo_.x()) / cell_), 0, nx_ - 1);
      const int cy = std::clamp(static_cast<int>((points(i, 1) - lo_.y()) / cell_), 0, ny_ - 1);
      cell_of[i] = cy * nx_ + cx;
      ++start_[cell_of[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    order_.resize(points.rows());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (Eigen::Index i = 0; i < points.rows(); ++i) order_[fill[cell_of[i]]++] = static_cast<int>(i);
  }

  // Calls f(i) for every sample in the cells that overlap the square x0 ± r.
  template <class F>
  void visit(const Eigen::Vector2d& x0, double r, F&& f) const {
    if (order_.empty()) return;
    const int x_lo = std::max(0, static_cast<int>(std::floor((x0.x() - r - lo_.x()) / cell_)));
    const int x_hi = std::min(nx_ - 1, static_cast<int>(std::floor((x0.x() + r - lo_.x()) / cell_)));
    const int y_lo = std::max(0, static_cast<int>(std::floor((x0.y() - r - lo_.y()) / cell_)));
    const int y_hi = std::min(ny_ - 1, static_cast<int>(std::floor((x0.y() + r - lo_.y()) / cell_)));
    for (int cy = y_lo; cy <= y_hi; ++cy)
      for (int cx = x_lo; cx <= x_hi; ++cx)
        for (int k = start_[cy * nx_ + cx]; k < start_[cy * nx_ + cx + 1]; ++k) f(order_[k]);
  }

 private:
  double cell_;
  Eigen::Vector2d lo_ = Eigen::Vector2d::Zero();
  int nx_ = 0, ny_ = 0;
  std::vector<int> start_, order_;
};

Moments gather(const Eigen::Vector2d& x0, const Eigen::MatrixX2d& samples,
               const Eigen::MatrixX2d& displacements, double k, double cutoff,
               const Buckets* buckets) {
  Moments m;
  const double s = 1.0 / (2 * k * k);  // Eq. 9: s = 1 / 2k²
  const double r2 = cutoff * cutoff * k * k;
  auto add = [&](Eigen::Index i) {
    const Eigen::Vector2d x = samples.row(i).transpose() - x0;
    const double q = x.squaredNorm();
    if (q > r2) return;
    m.add(x, displacements.row(i).transpose(), std::exp(-s * q));
  };
  if (buckets) {
    buckets->visit(x0, cutoff * k, add);
  } else {
    for (Eigen::Index i = 0; i < samples.rows(); ++i) add(i);
  }
  return m;
}

// Cubic convolution weights (Keys, a = −½: reproduces polynomials up to degree 2).
void cubic_weights(double f, double w[4]) {
  const double f2 = f * f, f3 = f2 * f;
  w[0] = -0.5 * f3 + f2 - 0.5 * f;
  w[1] = 1.5 * f3 - 2.5 * f2 + 1;
  w[2] = -1.5 * f3 + 2 * f2 + 0.5 * f;
  w[3] = 0.5 * f3 - 0.5 * f2;
}

// Vertex displacements of an n × n grid, with one ghost vertex on each side (linear
// extrapolation) so that the cubic interpolation keeps its affine precision up to the box's edge.
struct VertexGrid {
  explicit VertexGrid(int n_) : n(n_), values(static_cast<std::size_t>(n_ + 2) * (n_ + 2)) {}
  Eigen::Vector2d& at(int i, int j) { return values[(j + 1) * (n + 2) + (i + 1)]; }
  const Eigen::Vector2d& at(int i, int j) const { return values[(j + 1) * (n + 2) + (i + 1)]; }
  int n;
  std::vector<Eigen::Vector2d> values;
};

// The shape field's slope at x0, by differences over ±1 px (one-sided at the image's edge).
Eigen::Matrix2d shape_slope(const cv::Mat& shape, const Eigen::Vector2d& x0) {
  const float px = static_cast<float>(x0.x()), py = static_cast<float>(x0.y());
  const float x_lo = std::max(0.f, px - 1), x_hi = std::min(shape.cols - 1.f, px + 1);
  const float y_lo = std::max(0.f, py - 1), y_hi = std::min(shape.rows - 1.f, py + 1);
  const cv::Vec2f gx = (sample_field(shape, x_hi, py) - sample_field(shape, x_lo, py)) / (x_hi - x_lo);
  const cv::Vec2f gy = (sample_field(shape, px, y_hi) - sample_field(shape, px, y_lo)) / (y_hi - y_lo);
  Eigen::Matrix2d slope;
  slope << gx[0], gy[0], gx[1], gy[1];
  return slope;
}

// The LOESS estimate at every vertex box.x + i·hx, box.y + j·hy (parallel over grid rows),
// counted into `local`.
void estimate_vertices(const cv::Mat& shape, const Eigen::MatrixX2d& samples,
                       const Eigen::MatrixX2d& moved, const cv::Rect& box, double hx, double hy,
                       double k, const LoessOptions& options, VertexGrid& grid,
                       LoessSummary& local) {
  const int n = grid.n;
  const Buckets buckets(samples, kCutoff * k);
  std::vector<int> regularised(n, 0), fallback(n, 0);
  std::vector<double> change(n, 0);
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d x0(box.x + i * hx, box.y + j * hy);
        const cv::Vec2f f = sample_field(shape, static_cast<float>(x0.x()), static_cast<float>(x0.y()));
        const Eigen::Vector2d prior(f[0], f[1]);
        const Moments m = gather(x0, samples, moved, k, kCutoff, &buckets);
        bool reg = false;
        const Eigen::Vector2d d = solve(m, prior, shape_slope(shape, x0), k, options, &reg);
        grid.at(i, j) = d;
        regularised[j] += reg;
        fallback[j] += m.w <= 0;
        change[j] = std::max(change[j], (d - prior).norm());
      }
    }
  });
  for (int j = 0; j < n; ++j) {
    local.regularised += regularised[j];
    local.fallback += fallback[j];
    local.max_change_px = std::max(local.max_change_px, change[j]);
  }
}

// The ghost vertices, by linear extrapolation of the outer two.
void extrapolate_ghosts(VertexGrid& grid) {
  const int n = grid.n;
  for (int j = 0; j < n; ++j) {
    grid.at(-1, j) = 2 * grid.at(0, j) - grid.at(1, j);
    grid.at(n, j) = 2 * grid.at(n - 1, j) - grid.at(n - 2, j);
  }
  for (int i = -1; i <= n; ++i) {
    grid.at(i, -1) = 2 * grid.at(i, 0) - grid.at(i, 1);
    grid.at(i, n) = 2 * grid.at(i, n - 1) - grid.at(i, n - 2);
  }
}

// Separable cubic interpolation of the grid over `box` (along x for every grid row, then along
// y per pixel), blended into `out` across the outer grid cell (smoothstep of the distance to the
// box's edge) unless the box reaches the image's edge there.
void interpolate_into(const VertexGrid& grid, const cv::Rect& box, double hx, double hy,
                      cv::Mat& out) {
  const int n = grid.n;
  std::vector<int> col_cell(box.width);
  std::vector<double> col_w(4 * box.width);
  for (int x = 0; x < box.width; ++x) {
    const double g = x / hx;
    const int c = std::min(n - 2, static_cast<int>(std::floor(g)));
    col_cell[x] = c;
    cubic_weights(g - c, &col_w[4 * x]);
  }
  std::vector<Eigen::Vector2d> rows_x(static_cast<std::size_t>(n + 2) * box.width);
  for (int j = -1; j <= n; ++j) {
    for (int x = 0; x < box.width; ++x) {
      const double* w = &col_w[4 * x];
      Eigen::Vector2d v = Eigen::Vector2d::Zero();
      for (int t = 0; t < 4; ++t) v += w[t] * grid.at(col_cell[x] - 1 + t, j);
      rows_x[(j + 1) * box.width + x] = v;
    }
  }
  cv::parallel_for_(cv::Range(0, box.height), [&](const cv::Range& range) {
    for (int y = range.start; y < range.end; ++y) {
      const double g = y / hy;
      const int c = std::min(n - 2, static_cast<int>(std::floor(g)));
      double w[4];
      cubic_weights(g - c, w);
      const double dy_edge = std::min(box.y > 0 ? y / hy : 1e9,
                                      box.br().y < out.rows ? (box.height - 1 - y) / hy : 1e9);
      cv::Vec2f* o = out.ptr<cv::Vec2f>(box.y + y) + box.x;
      for (int x = 0; x < box.width; ++x) {
        Eigen::Vector2d v = Eigen::Vector2d::Zero();
        for (int t = 0; t < 4; ++t) v += w[t] * rows_x[(c + t) * box.width + x];
        const double dx_edge = std::min(box.x > 0 ? x / hx : 1e9,
                                        box.br().x < out.cols ? (box.width - 1 - x) / hx : 1e9);
        const double e = std::min(1.0, std::min(dx_edge, dy_edge));
        const double r = e * e * (3 - 2 * e);
        o[x] = cv::Vec2f(static_cast<float>(r * v.x() + (1 - r) * o[x][0]),
                         static_cast<float>(r * v.y() + (1 - r) * o[x][1]));
      }
    }
  });
}

}  // namespace

Eigen::Vector2d loess_at(const Eigen::Vector2d& x0, const Eigen::MatrixX2d& samples,
                         const Eigen::MatrixX2d& displacements, const Eigen::Vector2d& prior,
                         const Eigen::Matrix2d& prior_slope, double bandwidth_px,
                         const LoessOptions& options, bool* regularised) {
  CHARANIM_ASSERT(samples.rows() == displacements.rows() && bandwidth_px > 0);
  const Moments m = gather(x0, samples, displacements, bandwidth_px, kCutoff, nullptr);
  return solve(m, prior, prior_slope, bandwidth_px, options, regularised);
}

cv::Mat loess_detail_field(const cv::Mat& shape, const Eigen::MatrixX2d& samples,
                           const Eigen::MatrixX2d& moved, const cv::Rect& region,
                           const LoessOptions& options, LoessSummary* summary) {
  ensure_valid(options);
  CHARANIM_ASSERT(shape.type() == CV_32FC2 && samples.rows() == moved.rows());
  cv::Mat out = shape.clone();
  const cv::Rect image(0, 0, shape.cols, shape.rows);
  const int mx = static_cast<int>(std::lround(region.width * kMargin));
  const int my = static_cast<int>(std::lround(region.height * kMargin));
  const cv::Rect box = cv::Rect(region.x - mx, region.y - my, region.width + 2 * mx,
                                region.height + 2 * my) & image;
  LoessSummary local;
  local.grid_box = box;
  local.samples = static_cast<int>(samples.rows());
  if (box.width < 2 || box.height < 2) {
    if (summary) *summary = local;
    return out;
  }

  // Grid vertices at box.x + i·hx, box.y + j·hy (the last ones on the box's far edge).
  const int n = options.grid;
  const double hx = (box.width - 1.0) / (n - 1), hy = (box.height - 1.0) / (n - 1);
  const double h = std::max(hx, hy);
  const double k = options.bandwidth * h;
  local.grid_width = local.grid_height = n;
  local.spacing_px = h;
  local.bandwidth_px = k;
  VertexGrid grid(n);
  estimate_vertices(shape, samples, moved, box, hx, hy, k, options, grid, local);
  extrapolate_ghosts(grid);
  interpolate_into(grid, box, hx, hy, out);
  if (summary) *summary = local;
  return out;
}

}  // namespace charanim
