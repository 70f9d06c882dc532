#include "charanim/pipeline/report.hpp"

#include <nlohmann/json.hpp>

namespace charanim {

namespace {
nlohmann::json optional_number(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
nlohmann::json fit_json(const FitReport& f) {
  return {{"method", f.method}, {"kernels", f.kernels}, {"rms_px", f.rms_px},
          {"converged", f.converged}, {"iterations", f.iterations}};
}
nlohmann::json detail_json(const std::optional<DetailReport>& d) {
  if (!d) return nullptr;
  return {{"grid", {d->grid_width, d->grid_height}}, {"bandwidth_px", d->bandwidth_px},
          {"regularised", d->regularised}, {"fallback", d->fallback},
          {"max_change_px", d->max_change_px}};
}
nlohmann::json folds_json(const FoldReport& f) {
  return {{"passes", f.passes}, {"repaired_fraction", f.repaired_fraction},
          {"damping", f.damping}, {"worst_jacobian_before", f.worst_jacobian_before},
          {"worst_jacobian_after", f.worst_jacobian_after}};
}

nlohmann::json face_json(const std::optional<FaceReport>& f) {
  if (!f) return nullptr;
  return {{"detector", f->detector},
          {"score", f->score},
          {"box", {f->box[0], f->box[1], f->box[2], f->box[3]}},
          {"landmarks", f->landmarks},
          {"yaw_estimate", f->yaw_estimate}};
}

nlohmann::json report_json(const AnimateReport& r) {
  nlohmann::json j;
  j["version"] = r.version;
  j["input"] = {{"path", r.input_path}, {"width", r.width}, {"height", r.height}};
  j["input"]["orientation"] = r.orientation;
  j["extraction"] = {{"source", r.extraction_source},
                     {"box", {r.box[0], r.box[1], r.box[2], r.box[3]}}};
  j["anchors"] = r.anchors;
  j["part"] = {{"kind", r.part},
               {"detector", r.part_detector},
               {"reason", r.part_reason},
               {"box", {r.part_box[0], r.part_box[1], r.part_box[2], r.part_box[3]}},
               {"removed_crossing_anchors", r.removed_crossing_anchors}};
  j["face"] = face_json(r.face);
  j["warnings"] = r.warnings;
  j["timings_ms"] = {{"extract", r.timings_ms.extract},   {"correspond", r.timings_ms.correspond},
                     {"fit", r.timings_ms.fit},           {"detail", optional_number(r.timings_ms.detail)},
                     {"render", r.timings_ms.render},     {"encode", r.timings_ms.encode},
                     {"total", r.timings_ms.total}};
  // `fit` is the forward field A → B; the backward field is reported beside it.
  j["fit"] = fit_json(r.fit_forward);
  j["fit_backward"] = fit_json(r.fit_backward);
  j["detail"] = {{"forward", detail_json(r.detail_ab)}, {"backward", detail_json(r.detail_ba)}};
  j["folds"] = {{"forward", folds_json(r.folds_ab)}, {"backward", folds_json(r.folds_ba)}};
  j["frames"] = r.frames;
  j["fps"] = r.fps;
  j["quality"] = {{"foldover_fraction", optional_number(r.foldover_fraction)},
                  {"ghosting_mid", optional_number(r.ghosting_mid)},
                  {"crossdissolve_ghosting_mid", optional_number(r.crossdissolve_ghosting_mid)},
                  {"temporal_jump", optional_number(r.temporal_jump)}};
  j["output"] = {{"path", r.output_path}, {"format", r.output_format}, {"bytes", r.output_bytes}};
  return j;
}

}  // namespace

std::string to_json(const AnimateReport& report) { return report_json(report).dump(2) + "\n"; }

std::string to_json(const std::vector<BatchEntry>& entries) {
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  for (const BatchEntry& e : entries) {
    if (e.report) {
      all.push_back(nlohmann::ordered_json(report_json(*e.report)));
    } else {
      all.push_back({{"input", e.input}, {"error", e.error}, {"exit_code", e.exit_code}});
    }
  }
  return all.dump(2) + "\n";
}

}  // namespace charanim
