#pragma once
// The `--report` JSON (README, "The report"). A figure the pipeline cannot compute yet is
// absent from the struct's optional and written as null, never invented.

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace charanim {

struct FitReport {
  std::string method;
  int kernels = 0;
  double rms_px = 0;
  bool converged = false;
  int iterations = 0;
};

struct DetailReport {  // the LOESS detail field of one direction
  int grid_width = 0, grid_height = 0;
  double bandwidth_px = 0;
  int regularised = 0;   // vertices whose neighbourhood needed the ridge
  int fallback = 0;      // vertices with no sample near them (kept the shape field)
  double max_change_px = 0;  // largest change from the shape field at a vertex
};

struct FoldReport {  // fold prevention of one field
  int passes = 0;                // local smoothing passes
  double repaired_fraction = 0;  // fraction of the character's pixels the passes changed
  double damping = 1;            // global factor applied after them (1 = none)
  double worst_jacobian_before = 1, worst_jacobian_after = 1;
};

struct FaceReport {             // the face the landmarks were read on (key pose A's)
  std::string detector;         // "dlib"
  double score = 0;             // the detector's confidence
  std::array<double, 4> box{};  // x, y, width, height in pixels
  std::vector<std::array<double, 2>> landmarks;  // the 68 points [x, y], dlib's labels
  double yaw_estimate = 0;  // the nose tip's offset from the jaw's midline / jaw width
};

struct AnimateReport {
  std::string version;
  std::string input_path;
  int width = 0;
  int height = 0;
  int orientation = 1;  // the input's EXIF orientation, applied on reading (width, height: upright)
  std::string extraction_source;  // how the matte was made
  int box[4] = {0, 0, 0, 0};      // character box x, y, w, h
  int anchors = 0;
  std::string part;               // the moving part: "head", "whole", "rect", "mask"
  std::string part_detector;      // how `auto` found the head: dlib, cascade, silhouette, none
  std::string part_reason;        // why
  std::optional<FaceReport> face;     // absent when no face's landmarks were read
  std::vector<std::string> warnings;  // said on stderr too (a face model that cannot be read)
  int part_box[4] = {0, 0, 0, 0};
  int removed_crossing_anchors = 0;
  struct Timings {
    double extract = 0, correspond = 0, fit = 0, render = 0, encode = 0, total = 0;
    std::optional<double> detail;  // LOESS detail and fold prevention
  } timings_ms;
  FitReport fit_forward;   // A → B
  FitReport fit_backward;  // B → A
  std::optional<DetailReport> detail_ab, detail_ba;  // absent with --no-detail
  FoldReport folds_ab, folds_ba;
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

// One input of a batch run: its report, or the one-line error and exit code it failed with.
struct BatchEntry {
  std::string input;
  std::optional<AnimateReport> report;  // absent when the input failed
  std::string error;
  int exit_code = 0;
};

// Pretty-printed JSON array, one object per entry: the report, or {input, error, exit_code}.
std::string to_json(const std::vector<BatchEntry>& entries);

}  // namespace charanim
