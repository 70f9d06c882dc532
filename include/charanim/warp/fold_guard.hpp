#pragma once
// Fold prevention at the source (DESIGN step 6: a fold is a defect to prevent, not to hide).
//
// The forward warp x ↦ x + t·s·D(x) folds where det(I + u ∇D) ≤ 0 for some u = t·s ∈ (0, s].
// det(I + u J) = 1 + u tr J + u² det J, a quadratic in u; its smallest positive root u*(x) is the
// largest scale at which pixel x is still unfolded. The field is damped globally by
// s = margin · min over the character of u* when that minimum is ≤ 1 (else s = 1), so that no
// rendered frame folds.
//
// SIMPLIFIED FOR NOW: the damping is one global factor. A field that folds only in one place is
// weakened everywhere; a spatially varying damping (or a re-fit with a bounded gradient) keeps
// more of the motion and is the better tool.

#include <opencv2/core.hpp>

namespace charanim {

// Trace and determinant of ∇D at pixel (x, y) by central differences (one-sided at the border),
// so that det(I + u∇D) = 1 + u·trace + u²·det. The one definition behind foldover_fraction
// (METRICS.md) and fold_free_scale.
struct GradientTerms {
  double trace = 0;
  double det = 0;
};
GradientTerms displacement_gradient_terms(const cv::Mat& displacement, int x, int y);

// The largest s ∈ (0, 1] (times `margin`) for which x ↦ x + u·D(x) has a positive Jacobian
// determinant at every pixel of `inside` (CV_8UC1, non-zero = counted) for all u ∈ [0, s].
// D is CV_32FC2. Returns 1 when D never folds there.
double fold_free_scale(const cv::Mat& displacement, const cv::Mat& inside, double margin = 0.8);

}  // namespace charanim
