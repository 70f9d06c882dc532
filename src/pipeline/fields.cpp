#include "charanim/pipeline/fields.hpp"

#include <chrono>
#include <cmath>
#include <future>

#include "charanim/regression/erbf.hpp"
#include "charanim/regression/loess.hpp"
#include "charanim/warp/fold_guard.hpp"

namespace charanim {

namespace {

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

DetailReport detail_report(const LoessSummary& s) {
  return DetailReport{s.grid_width, s.grid_height, s.bandwidth_px, s.regularised, s.fallback,
                      s.max_change_px};
}

FoldReport fold_report(const FoldRepair& r) {
  return FoldReport{r.passes, r.repaired_fraction, r.damping, r.worst_before, r.worst_after};
}

// The box of a set of points, grown to whole pixels and clipped to the picture.
cv::Rect bounding_box(const Eigen::MatrixX2d& points, cv::Size size) {
  if (points.rows() == 0) return {};
  const Eigen::Vector2d lo = points.colwise().minCoeff(), hi = points.colwise().maxCoeff();
  const int x0 = static_cast<int>(std::floor(lo.x())), y0 = static_cast<int>(std::floor(lo.y()));
  const int x1 = static_cast<int>(std::ceil(hi.x())), y1 = static_cast<int>(std::ceil(hi.y()));
  return cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) & cv::Rect(0, 0, size.width, size.height);
}

// One direction's shape field: its dense grid and its values at the samples.
struct Shape {
  cv::Mat grid;
  Eigen::MatrixX2d at_samples;
  FitReport report;
};

Shape fit_shape(const Anchors& anchors, const AnimateOptions& options, DeformerKind kind,
                cv::Size size) {
  Shape s;
  if (kind == DeformerKind::erbf || kind == DeformerKind::rbf) {
    // Directly, so that the report keeps the kernel count and the refinement's verdict.
    ErbfOptions fit = options.fit;
    fit.shape = kind == DeformerKind::erbf ? KernelShape::elliptic : KernelShape::circular;
    FitSummary summary;
    const ErbfField field = fit_erbf(anchors, fit, &summary);
    s.grid = field.displacement_on_grid(size);
    s.at_samples = field.evaluate(anchors.from);
    s.report = FitReport{summary.method, summary.kernels, summary.rms_px, summary.converged,
                         summary.iterations};
    return s;
  }
  DeformerOptions deformer;
  deformer.mls = options.mls;
  deformer.tps = options.tps;
  const std::unique_ptr<Deformer> d = make_deformer(kind, deformer);
  const DeformerSummary& summary = d->fit(anchors);
  s.grid = d->displacement_on_grid(size);
  s.at_samples = d->evaluate(anchors.from);
  s.report = FitReport{summary.method, 0, summary.rms_px, summary.converged, 0};
  return s;
}

}  // namespace

DisplacementFields make_fields(const Preparation& prep, const AnimateOptions& options,
                               DeformerKind kind, Progress& progress, AnimateReport& report) {
  const cv::Size size = prep.image.size();
  const Anchors& anchors = prep.anchors;
  const KeyPoses& poses = prep.poses;
  auto start = std::chrono::steady_clock::now();
  Shape ab, ba;
  {
    // The two directions are independent fits: the backward one on a thread of its own.
    ProgressStage stage(progress, "fit", 2);
    const Anchors reversed = anchors.reversed();
    std::future<Shape> backward = std::async(std::launch::async, fit_shape, std::cref(reversed),
                                             std::cref(options), kind, size);
    ab = fit_shape(anchors, options, kind, size);
    stage.step(1);
    ba = backward.get();
    stage.step(2);
  }
  report.fit_forward = ab.report;
  report.fit_backward = ba.report;
  report.timings_ms.fit = ms_since(start);
  start = std::chrono::steady_clock::now();

  DisplacementFields fields{std::move(ab.grid), std::move(ba.grid)};
  {
    ProgressStage stage(progress, "detail", 2);
    if (options.detail) {
      // LOESS over the moving part (paper §5.5): the samples are the anchors' origins, moved by
      // the fitted shape field (or, with anchor_targets, to the anchors' own targets).
      const cv::Rect part_ab = poses.part.box | bounding_box(anchors.from, size);
      const cv::Rect part_ba = poses.part.box | bounding_box(anchors.to, size);
      const bool targets = options.loess.anchor_targets;
      LoessSummary sa, sb;
      const Eigen::MatrixX2d moved_ab = targets ? anchors.displacement() : ab.at_samples;
      const Eigen::MatrixX2d moved_ba =
          targets ? Eigen::MatrixX2d(-anchors.displacement()) : ba.at_samples;
      std::future<cv::Mat> backward = std::async(
          std::launch::async, loess_detail_field, std::cref(fields.d_ba), std::cref(anchors.to),
          std::cref(moved_ba), part_ba, std::cref(options.loess), &sb);
      fields.d_ab =
          loess_detail_field(fields.d_ab, anchors.from, moved_ab, part_ab, options.loess, &sa);
      stage.step(1);
      fields.d_ba = backward.get();
      report.detail_ab = detail_report(sa);
      report.detail_ba = detail_report(sb);
    }
    // Fold prevention at the source: bound the gradient where a field would fold inside the
    // character (locally; globally only as the last resort).
    const cv::Mat inside_b = poses.b.alpha > 0;
    std::future<FoldRepair> folds_ba =
        std::async(std::launch::async, repair_folds, std::ref(fields.d_ba), std::cref(inside_b),
                   std::cref(options.folds));
    report.folds_ab = fold_report(repair_folds(fields.d_ab, poses.a.alpha > 0, options.folds));
    report.folds_ba = fold_report(folds_ba.get());
    stage.step(2);
  }
  report.timings_ms.detail = ms_since(start);
  return fields;
}

}  // namespace charanim
