#include "charanim/pipeline/compare.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/image_io.hpp"
#include "charanim/io/kitti_flow.hpp"
#include "charanim/pipeline/fields.hpp"
#include "charanim/pipeline/prepare.hpp"
#include "charanim/render/background.hpp"
#include "charanim/render/frame_renderer.hpp"
#include "charanim/render/quality.hpp"
#include "charanim/version.hpp"

namespace charanim {
namespace fs = std::filesystem;

std::optional<std::string> CompareOptions::validate() const {
  return first_problem({animate.validate(),
                        check_range("sequence_frames", sequence_frames, 3, 240),
                        check_range("cell_width", cell_width, 64, 2048)});
}

namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

// The pixels the EPE counts: `inside` (≥ 128) where the truth is valid.
struct Truth {
  KittiFlow flow;
  cv::Mat inside;  // CV_8UC1
};

// METRICS.md "EPE": mean ‖estimate − truth‖ over the counted pixels; nullopt when there are none.
std::optional<double> end_point_error(const cv::Mat& estimate, const Truth& truth) {
  double sum = 0;
  long long count = 0;
  for (int y = 0; y < truth.inside.rows; ++y) {
    const std::uint8_t* in = truth.inside.ptr<std::uint8_t>(y);
    const cv::Vec2f* e = estimate.ptr<cv::Vec2f>(y);
    for (int x = 0; x < truth.inside.cols; ++x) {
      if (in[x] < 128) continue;
      const auto t = truth.flow.at(x, y);
      if (!t) continue;
      sum += std::hypot(e[x][0] - (*t)[0], e[x][1] - (*t)[1]);
      ++count;
    }
  }
  if (count == 0) return std::nullopt;
  return sum / static_cast<double>(count);
}

// METRICS.md "reconstruction L1": mean |warped − B| with colours in [0, 1] over B's character
// pixels (alpha ≥ 128); both premultiplied BGRA, so that an uncovered pixel counts as black.
std::optional<double> reconstruction_l1(const cv::Mat& warped_a, const cv::Mat& b) {
  double sum = 0;
  long long count = 0;
  for (int y = 0; y < b.rows; ++y) {
    const cv::Vec4b* w = warped_a.ptr<cv::Vec4b>(y);
    const cv::Vec4b* p = b.ptr<cv::Vec4b>(y);
    for (int x = 0; x < b.cols; ++x) {
      if (p[x][3] < 128) continue;
      for (int c = 0; c < 3; ++c) sum += std::abs(static_cast<int>(w[x][c]) - p[x][c]);
      ++count;
    }
  }
  if (count == 0) return std::nullopt;
  return sum / (3.0 * 255.0 * static_cast<double>(count));
}

cv::Mat grey(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  return g;
}

// The rows of the comparison: every deformer with detail, then ERBF without it.
std::vector<DeformerComparison> rows() {
  std::vector<DeformerComparison> r;
  for (DeformerKind kind : kDeformerKinds) {
    DeformerComparison c;
    c.name = to_string(kind);
    c.kind = kind;
    r.push_back(std::move(c));
  }
  DeformerComparison ablation;
  ablation.name = "erbf (no detail)";
  ablation.kind = DeformerKind::erbf;
  ablation.detail = false;
  r.push_back(std::move(ablation));
  return r;
}

// The true flow and the pixels it counts, read first so that a bad flow file is said before the
// work; the mask defaults to A's matte later (fill_truth_mask).
std::optional<Truth> read_truth(const CompareOptions& options) {
  if (options.truth.empty()) return std::nullopt;
  if (options.animate.second_pose.empty()) {
    throw Error(ErrorCode::usage, "--truth needs --second-pose (the flow is from INPUT to it)");
  }
  Truth truth;
  truth.flow = read_kitti_flow(options.truth);
  if (!options.truth_mask.empty()) {
    truth.inside = grey(read_image(options.truth_mask, options.animate.read).bgr);
  }
  return truth;
}

void fill_truth_mask(Truth& truth, const KeyPoses& poses, const CompareOptions& options,
                     const fs::path& input) {
  if (truth.flow.raw.size() != poses.a.bgr.size()) {
    throw Error(ErrorCode::input, "the flow '" + options.truth.string() + "' is not the size of '" +
                                      input.string() + "'");
  }
  if (truth.inside.empty()) {
    truth.inside = poses.a.alpha;
  } else if (truth.inside.size() != poses.a.bgr.size()) {
    throw Error(ErrorCode::input, "the mask '" + options.truth_mask.string() +
                                      "' is not the size of '" + input.string() + "'");
  }
}

// What every row shares: the poses and anchors, the plate, the rendered times, the truth.
struct Shared {
  const Preparation& prep;
  const AnimateOptions& base;
  cv::Mat plate;
  std::vector<double> times, back_times;  // t = i/(n−1) and 1 − t
  const std::optional<Truth>& truth;
  cv::Mat a_layer, b_layer;  // the unwarped poses, premultiplied (for DIS's reconstruction)
};

// The temporal jump and mean render time over the sequence, then the middle frame.
void render_sequence(const FrameRenderer& renderer, const std::vector<double>& times,
                     Progress& progress, DeformerComparison& row) {
  const int n = static_cast<int>(times.size());
  {
    ProgressStage stage(progress, "render", n);
    std::vector<double> differences;
    cv::Mat previous;
    double render_ms = 0;
    for (int i = 0; i < n; ++i) {
      const auto frame_start = std::chrono::steady_clock::now();
      cv::Mat frame = renderer.render(times[i], times[i]).clone();  // render() reuses its buffer
      render_ms += elapsed_ms(frame_start);
      if (!previous.empty()) differences.push_back(mean_abs_difference(previous, frame));
      previous = std::move(frame);
      stage.step(i + 1);
    }
    row.temporal_jump = temporal_jump(differences);
    row.render_ms = render_ms / n;
  }
  row.middle = renderer.render(0.5, 0.5).clone();
}

// One row: its fields, figures and middle frame. A fit that fails is the row's error (the first
// one kept in `first_failure`), not the comparison's.
void compare_one(DeformerComparison& row, Shared& shared, Progress& progress,
                 std::optional<Error>& first_failure) {
  const KeyPoses& poses = shared.prep.poses;
  AnimateOptions o = shared.base;
  o.warp = row.kind;
  o.detail = row.detail;
  AnimateReport r;
  DisplacementFields fields;
  try {
    fields = make_fields(shared.prep, o, row.kind, progress, r);
  } catch (const Error& e) {
    row.error = e.what();
    if (!first_failure) first_failure = e;
    return;
  }
  row.rms_forward_px = r.fit_forward.rms_px;
  row.rms_backward_px = r.fit_backward.rms_px;
  row.fit_ms = r.timings_ms.fit;
  row.detail_ms = r.timings_ms.detail.value_or(0);

  const FrameRenderer renderer(poses, fields.d_ab, fields.d_ba, shared.plate, o.inverse);
  row.foldover_fraction =
      std::max(foldover_fraction(fields.d_ab, poses.a.alpha > 0, shared.times),
               foldover_fraction(fields.d_ba, poses.b.alpha > 0, shared.back_times));
  const WarpedLayers mid = renderer.warp(0.5);
  const WarpedLayers start_pose = renderer.warp(0.0), end_pose = renderer.warp(1.0);
  const double g = layer_ghosting(mid.a, mid.b);
  const double c = layer_ghosting(start_pose.a, end_pose.b);
  if (g >= 0) row.ghosting_mid = g;
  if (c >= 0) row.crossdissolve_ghosting_mid = c;
  if (g >= 0 && c > 0) row.ratio = g / c;
  if (shared.a_layer.empty()) {
    shared.a_layer = start_pose.a;
    shared.b_layer = end_pose.b;
  }
  if (poses.kind == KeyPoseKind::second_picture) {
    row.reconstruction_l1 = reconstruction_l1(end_pose.a, end_pose.b);
  }
  if (shared.truth) row.epe_px = end_point_error(fields.d_ab, *shared.truth);
  render_sequence(renderer, shared.times, progress, row);
}

// DIS optical flow between the two pictures, the baseline beside the deformers: its time, EPE
// and reconstruction L1.
void compare_dis(const Shared& shared, CompareResult& result) {
  const auto dis_start = std::chrono::steady_clock::now();
  const Image second = read_image(shared.base.second_pose, shared.base.read);
  const cv::Mat grey_a = grey(shared.prep.image.bgr), grey_b = grey(second.bgr);
  cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  cv::Mat flow_ab, flow_ba;
  dis->calc(grey_a, grey_b, flow_ab);
  dis->calc(grey_b, grey_a, flow_ba);
  result.dis_ms = elapsed_ms(dis_start);
  if (shared.truth) result.dis_epe_px = end_point_error(flow_ab, *shared.truth);
  // Backward warping: B's pixel x takes A's colour at x + F_BA(x).
  cv::Mat map(flow_ba.size(), CV_32FC2);
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x) {
      const cv::Vec2f f = flow_ba.at<cv::Vec2f>(y, x);
      map.at<cv::Vec2f>(y, x) = cv::Vec2f(x + f[0], y + f[1]);
    }
  cv::Mat warped;
  cv::remap(shared.a_layer, warped, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  result.dis_reconstruction_l1 = reconstruction_l1(warped, shared.b_layer);
}

cv::Mat comparison_plate(const Preparation& prep, const AnimateOptions& base) {
  cv::Mat plate_picture;
  const PlateSpec plate_spec = parse_plate(base.background.plate);
  if (plate_spec.kind == PlateKind::image)
    plate_picture = read_image(plate_spec.path, base.read).bgr;
  return make_background_plate(prep.image.bgr, prep.matte.alpha, base.background, plate_picture);
}

}  // namespace

CompareResult compare_deformers(const fs::path& input, const CompareOptions& options,
                                Progress& progress) {
  ensure_valid(options);
  const auto start = std::chrono::steady_clock::now();
  const AnimateOptions& base = options.animate;
  std::optional<Truth> truth = read_truth(options);
  CompareResult result;
  result.shared.version = kVersion;
  result.shared.input_path = input.string();
  const Preparation prep = prepare_poses(input, fs::path(), base, progress, result.shared);
  if (truth) fill_truth_mask(*truth, prep.poses, options, input);

  Shared shared{prep, base, comparison_plate(prep, base), {}, {}, truth, {}, {}};
  const int n = options.sequence_frames;
  for (int i = 0; i < n; ++i) {
    shared.times.push_back(static_cast<double>(i) / (n - 1));
    shared.back_times.push_back(1.0 - shared.times.back());
  }
  result.deformers = rows();
  std::optional<Error> first_failure;
  for (DeformerComparison& row : result.deformers)
    compare_one(row, shared, progress, first_failure);
  if (first_failure && std::all_of(result.deformers.begin(), result.deformers.end(),
                                   [](const DeformerComparison& d) { return !d.error.empty(); })) {
    throw *first_failure;
  }
  if (prep.poses.kind == KeyPoseKind::second_picture) compare_dis(shared, result);
  result.shared.timings_ms.total = elapsed_ms(start);
  return result;
}

namespace {

std::string figure(const std::optional<double>& v, const char* format) {
  if (!v) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, *v);
  return buf;
}

// The middle frame as opaque BGR (a transparent frame over a light grey checkerboard).
cv::Mat opaque(const cv::Mat& frame) {
  if (frame.channels() == 3) return frame;
  cv::Mat out(frame.size(), CV_8UC3);
  for (int y = 0; y < frame.rows; ++y)
    for (int x = 0; x < frame.cols; ++x) {
      const cv::Vec4b p = frame.at<cv::Vec4b>(y, x);
      const double a = p[3] / 255.0;
      const int check = ((x / 8 + y / 8) % 2) ? 200 : 235;
      for (int c = 0; c < 3; ++c) out.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<std::uint8_t>(a * p[c] + (1 - a) * check);
    }
  return out;
}

}  // namespace

cv::Mat compare_sheet(const CompareResult& result, int cell_width) {
  const std::size_t count = result.deformers.size();
  CHARANIM_ASSERT(count > 0 && cell_width > 0);
  const int columns = static_cast<int>(std::min<std::size_t>(4, count));
  const int grid_rows = static_cast<int>((count + columns - 1) / columns);
  const double scale = static_cast<double>(cell_width) / std::max(1, result.shared.width);
  const int picture_height = std::max(1, static_cast<int>(std::lround(result.shared.height * scale)));
  constexpr int kLine = 18, kLines = 3, kPad = 4;
  const int band = kLines * kLine + kPad;
  const int cell_height = picture_height + band;
  cv::Mat sheet(grid_rows * cell_height, columns * cell_width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double font_scale = 0.42;
  for (std::size_t i = 0; i < count; ++i) {
    const DeformerComparison& d = result.deformers[i];
    const int x0 = static_cast<int>(i % columns) * cell_width;
    const int y0 = static_cast<int>(i / columns) * cell_height;
    const cv::Rect picture(x0, y0, cell_width, picture_height);
    if (!d.middle.empty()) {
      cv::Mat scaled;
      cv::resize(opaque(d.middle), scaled, picture.size(), 0, 0,
                 scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
      scaled.copyTo(sheet(picture));
    } else {
      sheet(picture).setTo(cv::Scalar(220, 220, 220));
    }
    cv::rectangle(sheet, cv::Rect(x0, y0 + picture_height, cell_width, band),
                  cv::Scalar(40, 40, 40), cv::FILLED);
    std::vector<std::string> lines;
    lines.push_back(d.name);
    if (!d.error.empty()) {
      lines.push_back("failed:");
      lines.push_back(d.error.substr(0, 40));
    } else {
      lines.push_back("ratio " + figure(d.ratio, "%.3f") + "  fold " +
                      figure(d.foldover_fraction, "%.4f") + "  jump " +
                      figure(d.temporal_jump, "%.2f"));
      std::string third = "rms " + figure(d.rms_forward_px, "%.2f") + " px  " +
                          figure(d.fit_ms + d.detail_ms, "%.0f") + " ms";
      if (d.epe_px) third += "  EPE " + figure(d.epe_px, "%.2f");
      else if (d.reconstruction_l1) third += "  L1 " + figure(d.reconstruction_l1, "%.3f");
      lines.push_back(third);
    }
    for (std::size_t l = 0; l < lines.size(); ++l) {
      const cv::Point origin(x0 + kPad, y0 + picture_height + kLine * static_cast<int>(l + 1) - 4);
      cv::putText(sheet, lines[l], origin, font, font_scale,
                  l == 0 ? cv::Scalar(120, 230, 255) : cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    cv::rectangle(sheet, cv::Rect(x0, y0, cell_width, cell_height), cv::Scalar(255, 255, 255), 1);
  }
  return sheet;
}

std::string to_json(const CompareResult& result) {
  using nlohmann::json;
  auto opt = [](const std::optional<double>& v) -> json {
    if (v && std::isfinite(*v)) return *v;
    return nullptr;
  };
  const AnimateReport& s = result.shared;
  json deformers = json::array();
  for (const DeformerComparison& d : result.deformers) {
    json j = {{"name", d.name}, {"method", to_string(d.kind)}, {"detail", d.detail}};
    if (!d.error.empty()) {
      j["error"] = d.error;
    } else {
      j["ghosting_mid"] = opt(d.ghosting_mid);
      j["crossdissolve_ghosting_mid"] = opt(d.crossdissolve_ghosting_mid);
      j["ratio"] = opt(d.ratio);
      j["foldover_fraction"] = opt(d.foldover_fraction);
      j["temporal_jump"] = opt(d.temporal_jump);
      j["rms_px"] = {{"forward", d.rms_forward_px}, {"backward", d.rms_backward_px}};
      j["timings_ms"] = {{"fit", d.fit_ms}, {"detail", d.detail_ms}, {"fit_detail", d.fit_ms + d.detail_ms},
                         {"render_per_frame", d.render_ms}};
      j["epe_px"] = opt(d.epe_px);
      j["reconstruction_l1"] = opt(d.reconstruction_l1);
    }
    deformers.push_back(std::move(j));
  }
  json j = {
      {"version", s.version},
      {"input", {{"path", s.input_path}, {"width", s.width}, {"height", s.height}}},
      {"extraction_source", s.extraction_source},
      {"part", s.part},
      {"part_reason", s.part_reason},
      {"part_box", {s.part_box[0], s.part_box[1], s.part_box[2], s.part_box[3]}},
      {"anchors", s.anchors},
      {"timings_ms",
       {{"extract", s.timings_ms.extract}, {"correspond", s.timings_ms.correspond},
        {"total", s.timings_ms.total}}},
      {"deformers", deformers},
      {"reference",
       {{"name", "dis (opencv, medium)"},
        {"epe_px", opt(result.dis_epe_px)},
        {"reconstruction_l1", opt(result.dis_reconstruction_l1)},
        {"ms", result.dis_ms}}}};
  return j.dump(2) + "\n";
}

}  // namespace charanim
