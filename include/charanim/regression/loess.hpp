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
// 0.05 k²) the slope is a generalised ridge estimate that leans on the shape field's own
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
  // Vertices per side of the uniform grid over the region (the paper's is 50, which smooths away
  // the dense flow anchors' detail).
  int grid = 100;
  double bandwidth = 1.5;     // k of Eq. 9, × the grid spacing
  double prior_weight = 0.5;  // pseudo-samples of the shape field at each vertex
  // Pipeline: regress the anchors' own targets b_i rather than the shape field's F(a_i). The
  // local fit to the correspondences keeps the detail the shape field smooths away; false is
  // the paper's §5.5, which regresses the ERBF-moved samples.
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
