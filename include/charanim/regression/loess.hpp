#pragma once
// Detail preserving with locally weighted regression (paper §5.4–5.5, Eq. 9–17).
//
// The fitted shape field moves sample points x_i (contour samples and the other anchors' origins
// in key pose A) to y_i = x_i + F(x_i). On a uniform grid over the moving part (100 × 100
// vertices by default; the paper uses 50 × 50) each vertex x0 gets a Gaussian-weighted local
// linear regression of y on x (Eq. 9: w_i = exp(−‖x_i − x0‖² / 2k²)); its closed form
// (Eq. 13–17, multivariate) is
//   ŷ(x0) = μ_y + Σ_yx Σ_xx⁻¹ (x0 − μ_x).
// Written for the displacement d = y − x, the same estimate reads
//   ŷ(x0) = x0 + μ_d + Σ_dx Σ_xx⁻¹ (x0 − μ_x),
// which is identical when Σ_xx is invertible and makes the regularisation meaningful: where the
// samples near x0 lie on a line or are few (Σ_xx near singular, smallest eigenvalue below
// ridge · k²) the slope is a generalised ridge estimate that leans on the shape field's own
// slope at x0 in the directions the samples do not determine, rather than collapsing the
// neighbourhood. Where the samples near a vertex weigh
// little in total, the vertex falls back on the shape field itself, as if it carried
// `prior_weight` samples of its own (a vertex with no sample keeps F(x0)).
//
// The grid displacements are interpolated to every pixel bicubically (Catmull–Rom–type cubic
// convolution, which reproduces affine maps exactly) and blended into the shape field over the
// grid's outer cell, so the field stays continuous where the grid ends. Local linearity is what
// keeps interior detail (line art, texture) undistorted: within one bandwidth the motion is
// affine.

#include <optional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace charanim {

struct LoessOptions {
  // Vertices per side of the uniform grid over the region. The paper's 50 smooths away the dense
  // flow anchors' detail: mirror-mode median ghosting ratio over ../shared/data 0.826 at 50,
  // 0.797 at 100 (bandwidth 1.5 × spacing), 0.824 at 150 with bandwidth 1.0.
  int grid = 100;
  double bandwidth = 1.5;     // k of Eq. 9, × the grid spacing
  double cutoff = 3.0;        // samples farther than cutoff · k from a vertex are ignored
  double ridge = 0.05;        // Σ_xx counts as near singular below this eigenvalue, × k²
  double prior_weight = 0.5;  // pseudo-samples of the shape field at each vertex
  double margin = 0.1;        // the grid covers the region grown by this fraction per side
  // Pipeline: regress the anchors' own targets b_i rather than the shape field's F(a_i) (the
  // paper's §5.5 regresses the ERBF-moved samples). The local fit to the correspondences keeps
  // the detail the 18-kernel shape field smooths away, so it is the default — better than the
  // literal reading, measured: two-picture mean EPE on ../shared/data/twopose 2.557 → 2.453 px,
  // mirror-mode median ghosting ratio 0.942 → 0.940 (worse on no picture by more than 0.004).
  bool anchor_targets = true;
  std::optional<std::string> validate() const;
};

struct LoessSummary {
  int grid_width = 0, grid_height = 0;  // vertices
  double spacing_px = 0;                // grid spacing (the larger of x and y)
  double bandwidth_px = 0;              // k
  int samples = 0;                      // data points used
  int regularised = 0;                  // vertices whose Σ_xx needed the ridge
  int fallback = 0;                     // vertices with no sample within the cutoff
  double max_change_px = 0;             // largest |LOESS − shape field| at a vertex
  cv::Rect grid_box;                    // pixels the grid covers
};

// The LOESS estimate of the displacement at one point x0 from samples (x_i, d_i), n × 2 each;
// `prior` and `prior_slope` are the shape field's displacement and its Jacobian (row = component)
// at x0. Exposed for tests and tools.
Eigen::Vector2d loess_at(const Eigen::Vector2d& x0, const Eigen::MatrixX2d& samples,
                         const Eigen::MatrixX2d& displacements, const Eigen::Vector2d& prior,
                         const Eigen::Matrix2d& prior_slope, double bandwidth_px,
                         const LoessOptions& options = {},
                         bool* regularised = nullptr);

// The detail-preserving field. `shape` is the shape field F on every pixel (CV_32FC2, dx dy);
// `samples` are the points x_i in that field's source image and `moved` their displacements
// F(x_i) (n × 2); `region` is the moving part's box. Returns a field the size of `shape`: LOESS
// inside the grid, `shape` outside it. Throws Error(usage) for bad options.
cv::Mat loess_detail_field(const cv::Mat& shape, const Eigen::MatrixX2d& samples,
                           const Eigen::MatrixX2d& moved, const cv::Rect& region,
                           const LoessOptions& options = {}, LoessSummary* summary = nullptr);

}  // namespace charanim
