#pragma once
// Fold prevention at the source (a fold is a defect to prevent, not to hide).
//
// The forward warp x ↦ x + t·s·D(x) folds where det(I + u ∇D) ≤ 0 for some u = t·s ∈ (0, s].
// det(I + u J) = 1 + u tr J + u² det J, a quadratic in u; its smallest positive root u*(x) is the
// largest scale at which pixel x is still unfolded. The field is damped globally by
// s = margin · min over the character of u* when that minimum is ≤ 1 (else s = 1), so that no
// rendered frame folds: fold_free_scale(), the last resort.
//
// repair_folds() is the tool the pipeline uses: it bounds the displacement gradient only where
// the field would fold. Each pass finds the pixels whose worst Jacobian determinant over
// u ∈ [0, 1] is below `min_jacobian`, grows that set, and replaces the field there by a
// Gaussian-smoothed copy (blended in smoothly, wider each pass). Smoothing lowers the gradient
// where the field bends sharply — the usual cause of a fold: two nearby anchors pulled apart or
// across each other — and leaves the rest of the motion alone. A fold smoothing cannot remove
// (a large region mapped onto its mirror image, whose gradient is constant) remains after the
// passes; the field is then damped globally by fold_free_scale(), which always succeeds.

#include <optional>
#include <string>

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

// The smallest det(I + u∇D) over u ∈ [0, 1] at every pixel (CV_32FC1): ≤ 0 where some frame
// would fold there.
cv::Mat worst_jacobian(const cv::Mat& displacement);

struct FoldRepairOptions {
  double min_jacobian = 0.15;  // every pixel inside keeps det(I + u∇D) ≥ this for u ∈ [0, 1]
  int passes = 10;             // local smoothing passes before the global damping (0 = damping only)
  std::optional<std::string> validate() const;
};

struct FoldRepair {
  int passes = 0;              // local passes made
  double repaired_fraction = 0;// fraction of the inside pixels whose field the passes changed
  double damping = 1;          // global factor applied after the passes (1 = none)
  double worst_before = 1;     // smallest worst_jacobian inside, before
  double worst_after = 1;      // and after
};

// Makes `displacement` fold-free over `inside` (CV_8UC1, non-zero = counted) in place.
FoldRepair repair_folds(cv::Mat& displacement, const cv::Mat& inside,
                        const FoldRepairOptions& options = {});

}  // namespace charanim
