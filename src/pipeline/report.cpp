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
}  // namespace

std::string to_json(const AnimateReport& r) {
  nlohmann::json j;
  j["version"] = r.version;
  j["input"] = {{"path", r.input_path}, {"width", r.width}, {"height", r.height}};
  j["extraction"] = {{"source", r.extraction_source},
                     {"box", {r.box[0], r.box[1], r.box[2], r.box[3]}}};
  j["anchors"] = r.anchors;
  j["part"] = {{"kind", r.part},
               {"reason", r.part_reason},
               {"box", {r.part_box[0], r.part_box[1], r.part_box[2], r.part_box[3]}},
               {"removed_crossing_anchors", r.removed_crossing_anchors}};
  j["timings_ms"] = {{"extract", r.timings_ms.extract},   {"correspond", r.timings_ms.correspond},
                     {"fit", r.timings_ms.fit},           {"detail", optional_number(r.timings_ms.detail)},
                     {"render", r.timings_ms.render},     {"encode", r.timings_ms.encode},
                     {"total", r.timings_ms.total}};
  // `fit` is the forward field A → B (DESIGN); the backward field is reported beside it.
  j["fit"] = fit_json(r.fit_forward);
  j["fit_backward"] = fit_json(r.fit_backward);
  j["fit"]["fold_damping"] = r.fold_damping_ab;
  j["fit_backward"]["fold_damping"] = r.fold_damping_ba;
  j["frames"] = r.frames;
  j["fps"] = r.fps;
  j["quality"] = {{"foldover_fraction", optional_number(r.foldover_fraction)},
                  {"ghosting_mid", optional_number(r.ghosting_mid)},
                  {"crossdissolve_ghosting_mid", optional_number(r.crossdissolve_ghosting_mid)},
                  {"temporal_jump", optional_number(r.temporal_jump)}};
  j["output"] = {{"path", r.output_path}, {"format", r.output_format}, {"bytes", r.output_bytes}};
  return j.dump(2) + "\n";
}

}  // namespace charanim
