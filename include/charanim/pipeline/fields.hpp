#pragma once
// The fit and detail stages every job shares (paper §5.1–5.5, with fold prevention): the
// displacement fields D_AB and D_BA of a Preparation, by the chosen deformer, with the LOESS
// detail field on top and no fold inside the character. `animate` renders them;
// `compare` runs them once per deformer on the same anchors.

#include <opencv2/core.hpp>

#include "charanim/core/progress.hpp"
#include "charanim/pipeline/animate.hpp"
#include "charanim/pipeline/prepare.hpp"
#include "charanim/pipeline/report.hpp"
#include "charanim/warp/deformer.hpp"

namespace charanim {

struct DisplacementFields {
  cv::Mat d_ab;  // CV_32FC2 on A's pixels: A → B
  cv::Mat d_ba;  // CV_32FC2 on B's pixels: B → A
};

// Fits both fields with `kind` (options.fit for erbf/rbf, options.mls, options.tps), adds the
// LOESS detail field when options.detail, repairs folds. Fills report.fit_forward/backward,
// detail_ab/ba, folds_ab/ba and timings_ms.fit/detail.
DisplacementFields make_fields(const Preparation& prep, const AnimateOptions& options,
                               DeformerKind kind, Progress& progress, AnimateReport& report);

}  // namespace charanim
