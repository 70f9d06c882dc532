#pragma once
// The `--report` JSON (DESIGN.md, "Command line"). A figure the pipeline cannot compute yet is
// absent from the struct's optional and written as null, never invented.

#include <optional>
#include <string>

namespace charanim {

struct FitReport {
  std::string method;
  int kernels = 0;
  double rms_px = 0;
  bool converged = false;
  int iterations = 0;
};

struct AnimateReport {
  std::string version;
  std::string input_path;
  int width = 0;
  int height = 0;
  std::string extraction_source;  // how the matte was made
  int box[4] = {0, 0, 0, 0};      // character box x, y, w, h
  int anchors = 0;
  std::string part;               // the moving part: "head", "whole", "rect", "mask"
  std::string part_reason;        // why
  int part_box[4] = {0, 0, 0, 0};
  int removed_crossing_anchors = 0;
  struct Timings {
    double extract = 0, correspond = 0, fit = 0, render = 0, encode = 0, total = 0;
    std::optional<double> detail;  // the LOESS detail stage does not exist yet
  } timings_ms;
  FitReport fit_forward;   // A → B
  FitReport fit_backward;  // B → A
  double fold_damping_ab = 1;  // global factor applied to D_AB so that it does not fold (1 = none)
  double fold_damping_ba = 1;
  int frames = 0;
  double fps = 0;
  std::optional<double> foldover_fraction;
  std::optional<double> ghosting_mid;
  std::optional<double> crossdissolve_ghosting_mid;
  std::optional<double> temporal_jump;
  std::string output_path;
  std::string output_format;
  long long output_bytes = 0;
};

// Pretty-printed JSON text.
std::string to_json(const AnimateReport& report);

}  // namespace charanim
