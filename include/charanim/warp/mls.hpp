#pragma once
// Moving least squares image deformation (Schaefer, McPhail & Warren 2006, "Image deformation
// using moving least squares", SIGGRAPH), point handles — a comparison deformer beside ERBF.
//
// For each point v the best transform l_v of a class (affine, similarity, rigid) is fitted to
// the anchors p_i → q_i by weighted least squares,
//   l_v = argmin Σ_i w_i ‖l_v(p_i) − q_i‖²,   w_i = c_i / ‖p_i − v‖^{2α}      [Schaefer §2]
// (c_i the anchor's confidence weight, α the weight exponent), and f(v) = l_v(v). With centroids
// p* = Σ w_i p_i / Σ w_i, q* likewise, p̂_i = p_i − p*, q̂_i = q_i − q* (row vectors):
//   affine      f(v) = (v − p*) (Σ w_i p̂_iᵀ p̂_i)⁻¹ Σ w_j p̂_jᵀ q̂_j + q*            [§2.1]
//   similarity  f(v) = (v − p*) M_s + q*, M_s = (1/μ_s) Σ w_i [p̂_i; −p̂_i⊥]ᵀ [q̂_i; −q̂_i⊥],
//               μ_s = Σ w_i ‖p̂_i‖²                                                [§2.2]
//   rigid       f(v) = ‖v − p*‖ f⃗_r(v)/‖f⃗_r(v)‖ + q*, f⃗_r(v) = (v − p*) μ_s M_s, i.e. M_s
//               with its scale removed: the best rotation                           [§2.3]
// The field is returned as a displacement f(v) − v (pixels, core/image.hpp conventions).
//
// Properties (tested): f interpolates the anchors (w_i → ∞ as v → p_i; at v = p_i exactly the
// anchor's own target is returned, the weighted mean of the targets when several anchors share
// that position), reproduces any global transform of its class exactly, and is the identity when
// no anchor moves.
//
// Cost: every point sums over all n anchors (O(n) per point, one vectorised pass; nothing to
// precompute since the field is evaluated once per fit). Whole images are therefore evaluated
// on a coarse lattice (`step`, default 8 px) and interpolated bilinearly
// (warp/lattice_field.hpp) — how practical MLS tools reach interactive speed. Where the anchors
// agree with a smooth motion the bilinear fill is within a hundredth of a pixel of the exact
// field. Along dense contour anchors MLS creases the field across the contour (the fits on
// either side differ from the contour's own motion and the weights switch between them within
// a pixel or two), and there, within a pixel or two of the anchors, the fill departs from the
// exact field by up to about a pixel (rigid; less for affine).

#include <optional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "charanim/core/anchors.hpp"
#include "charanim/core/enum_names.hpp"

namespace charanim {

enum class MlsTransform {
  affine,      // l_v any affine map (may shear and scale non-uniformly)
  similarity,  // l_v rotation + uniform scale + translation
  rigid,       // l_v rotation + translation (the "as rigid as possible" variant)
};
CHARANIM_ENUM_NAMES(MlsTransform, {MlsTransform::affine, "affine"},
                    {MlsTransform::similarity, "similarity"}, {MlsTransform::rigid, "rigid"});

const char* to_string(MlsTransform transform);  // "affine" | "similarity" | "rigid"

struct MlsOptions {
  MlsTransform transform = MlsTransform::rigid;  // class of the local transform l_v
  double alpha = 1.0;  // weight exponent α in w_i = c_i / ‖p_i − v‖^{2α}; Schaefer et al. use 1
  int step = 8;        // px: lattice step of displacement_on_grid (1 = exact at every pixel)
  std::optional<std::string> validate() const;
};

class MlsField {
 public:
  MlsField() = default;  // no anchors: the identity field
  // Keeps the anchors with weight > 0. Throws Error(usage) for bad options and
  // Error(nothing_to_animate) for NaN or infinite values.
  MlsField(const Anchors& anchors, const MlsOptions& options);

  // f(v) − v at n points (n × 2).
  Eigen::MatrixX2d evaluate(const Eigen::MatrixX2d& points) const;
  Eigen::Vector2d evaluate(const Eigen::Vector2d& point) const;

  // The displacement on every pixel centre of `size`, CV_32FC2 (dx, dy): exact on a lattice of
  // `step` px, bilinear in between, parallel over rows; step = 0 uses options().step.
  cv::Mat displacement_on_grid(cv::Size size, int step = 0) const;

  const MlsOptions& options() const { return options_; }
  Eigen::Index anchors() const { return px_.size(); }

 private:
  MlsOptions options_;
  Eigen::ArrayXd px_, py_;  // anchor positions p_i
  Eigen::ArrayXd ex_, ey_;  // anchor displacements q_i − p_i
  Eigen::ArrayXd c_;        // anchor weights c_i > 0
};

}  // namespace charanim
