#include "charanim/pipeline/animate.hpp"

#include <chrono>
#include <filesystem>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/correspond/keypose.hpp"
#include "charanim/io/handles.hpp"
#include "charanim/pipeline/handle_pose.hpp"
#include "charanim/pipeline/fields.hpp"
#include "charanim/pipeline/prepare.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/render/frame_renderer.hpp"
#include "charanim/render/quality.hpp"
#include "charanim/warp/fold_guard.hpp"
#include "charanim/version.hpp"

namespace charanim {
namespace fs = std::filesystem;

std::optional<std::string> AnimateOptions::validate() const {
  return first_problem({read.validate(), extract.validate(), part.validate(), correspond.validate(),
                        fit.validate(), mls.validate(), tps.validate(), loess.validate(), schedule.validate(), writer.validate(),
                        background.validate(), folds.validate(), inverse.validate()});
}

namespace {

class Stopwatch {
 public:
  double lap_ms() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};


// D_AB as a Middlebury .flo (cv::writeOpticalFlow), written to a temporary file and renamed.
void write_flow_atomically(const fs::path& path, const cv::Mat& flow) {
  AtomicFile file(path);
  if (!cv::writeOpticalFlow(file.temp_path().string(), flow)) {
    throw Error(ErrorCode::input, "cannot write the flow file " + path.string());
  }
  file.commit();
}

}  // namespace

PartOptions part_from_argument(const std::string& value, const ReadOptions& read) {
  PartOptions part = parse_part(value);
  if (part.mode == PartMode::mask) {
    const Image mask = read_image(value, read);
    if (mask.has_alpha()) {
      part.mask = mask.alpha;
    } else {
      cv::cvtColor(mask.bgr, part.mask, cv::COLOR_BGR2GRAY);
    }
  }
  return part;
}

Preparation prepare_poses(const fs::path& input, const fs::path& output,
                          const AnimateOptions& options, Progress& progress, AnimateReport& report) {
  Preparation prep;
  Stopwatch lap;
  prep.image = read_image(input, options.read);
  check_memory_budget(input, output, prep.image.size(), options);  // before the big allocations
  const Image& image = prep.image;
  report.width = image.width();
  report.height = image.height();

  Matte& matte = prep.matte;
  {
    ProgressStage stage(progress, "extract", 0);
    ExtractOptions extract = options.extract;
    extract.seed = options.seed;
    matte = extract_character(image, extract);
  }
  report.extraction_source = matte.source;
  report.box[0] = matte.box.x;
  report.box[1] = matte.box.y;
  report.box[2] = matte.box.width;
  report.box[3] = matte.box.height;
  report.timings_ms.extract = lap.lap_ms();

  KeyPoses& poses = prep.poses;
  Anchors& anchors = prep.anchors;
  {
    ProgressStage stage(progress, "correspond", 0);
    if (!options.second_pose.empty() && !options.handles.empty()) {
      throw Error(ErrorCode::usage, "--second-pose and --handles cannot be used together");
    }
    if (!options.handles.empty()) {
      const std::vector<Handle> handles = read_handles(options.handles, image.size());
      HandlePoses h = make_handle_poses(image, matte, handles, options.fit);
      poses = std::move(h.poses);
      anchors = std::move(h.anchors);
    } else {
      cv::Mat regions_b;
      if (options.second_pose.empty()) {
        const MovingPart part = choose_moving_part(image, matte, options.part);
        poses = make_mirror_poses(image, matte, part);
      } else {
        ensure_not_same_file(options.second_pose, output);
        const Image second = read_image(options.second_pose, options.read);
        ExtractOptions extract = options.extract;
        extract.seed = options.seed;
        const Matte matte_b = extract_character(second, extract);
        poses = make_two_picture_poses(image, matte, second, matte_b);
        regions_b = matte_b.regions;
      }
      prep.correspondence = correspond(poses, matte.regions, regions_b, options.correspond);
      anchors = prep.correspondence->anchors;
      report.removed_crossing_anchors = prep.correspondence->removed_crossing;
    }
    report.part = poses.part.kind;
    report.part_reason = poses.part.reason;
    report.part_box[0] = poses.part.box.x;
    report.part_box[1] = poses.part.box.y;
    report.part_box[2] = poses.part.box.width;
    report.part_box[3] = poses.part.box.height;
  }
  report.anchors = static_cast<int>(anchors.size());
  report.timings_ms.correspond = lap.lap_ms();
  return prep;
}

AnimateReport animate_file(const fs::path& input, const fs::path& output,
                           const AnimateOptions& options, Progress& progress) {
  ensure_valid(options);
  ensure_not_same_file(input, output);
  const OutputFormat format = options.format ? *options.format : format_from_path(output);
  const PlateSpec plate_spec = parse_plate(options.background.plate);
  const bool transparent = plate_spec.kind == PlateKind::transparent;
  if (transparent && format == OutputFormat::mp4) {
    throw Error(ErrorCode::usage, "MP4 (H.264) has no alpha channel: use --background with a "
                                  "colour or a picture, or write .webp or .png for transparency");
  }

  AnimateReport report;
  report.version = kVersion;
  report.input_path = input.string();
  Stopwatch total, lap;
  Preparation prep = prepare_poses(input, output, options, progress, report);
  const Image& image = prep.image;
  const Matte& matte = prep.matte;
  const KeyPoses& poses = prep.poses;
  lap.lap_ms();

  const DisplacementFields fields = make_fields(prep, options, options.warp, progress, report);
  const cv::Mat& d_ab = fields.d_ab;
  const cv::Mat& d_ba = fields.d_ba;
  lap.lap_ms();
  if (!options.flow_out.empty()) {
    ensure_not_same_file(input, options.flow_out);
    ensure_not_same_file(options.flow_out, output);
  }

  cv::Mat plate_picture;
  if (plate_spec.kind == PlateKind::image) {
    ensure_not_same_file(plate_spec.path, output);
    plate_picture = read_image(plate_spec.path, options.read).bgr;
  }
  const cv::Mat plate =
      make_background_plate(image.bgr, matte.alpha, options.background, plate_picture);
  const FrameRenderer renderer(poses, d_ab, d_ba, plate, options.inverse);
  const std::vector<double> times = schedule_times(options.schedule);

  // Quality figures (METRICS.md): fold-over of both fields at the rendered times, ghosting of
  // the two warped layers at t = ½ against a plain cross-dissolve of the unwarped poses.
  {
    std::vector<double> back_times;
    for (double t : times) back_times.push_back(1 - t);
    const double fold_ab = foldover_fraction(d_ab, poses.a.alpha > 0, times);
    const double fold_ba = foldover_fraction(d_ba, poses.b.alpha > 0, back_times);
    report.foldover_fraction = std::max(fold_ab, fold_ba);
    const WarpedLayers mid = renderer.warp(0.5);
    const WarpedLayers ends{renderer.warp(0.0).a, renderer.warp(1.0).b};
    const double g = layer_ghosting(mid.a, mid.b);
    const double c = layer_ghosting(ends.a, ends.b);
    if (g >= 0) report.ghosting_mid = g;
    if (c >= 0) report.crossdissolve_ghosting_mid = c;
  }

  AnimationSpec spec;
  spec.size = image.size();
  spec.fps = options.schedule.effective_fps();
  spec.loop_count = options.schedule.loop_count();
  spec.transparent = transparent;
  spec.frames = static_cast<int>(times.size());
  std::unique_ptr<AnimationWriter> writer = open_animation_writer(output, format, spec, options.writer);
  if (format == OutputFormat::gif && options.writer.gif.palette == GifPalette::global) {
    // One palette for the whole GIF: sample both key poses and the half-way frame.
    for (double t : {0.0, 0.5, 1.0}) writer->add_palette_sample(renderer.render(t, t));
  }
  double render_ms = 0, encode_ms = 0;
  std::vector<double> differences;
  cv::Mat frame, previous;  // two buffers, swapped: no allocation per frame
  {
    ProgressStage stage(progress, "render", static_cast<int>(times.size()));
    Stopwatch frame_clock;
    for (std::size_t i = 0; i < times.size(); ++i) {
      const double t = times[i];
      renderer.render_into(t, t, frame);
      render_ms += frame_clock.lap_ms();
      writer->push(frame);
      encode_ms += frame_clock.lap_ms();
      if (i > 0) differences.push_back(mean_abs_difference(previous, frame));
      std::swap(frame, previous);
      frame_clock.lap_ms();
      stage.step(static_cast<int>(i + 1));
    }
    Stopwatch finish_clock;
    writer->finish();
    encode_ms += finish_clock.lap_ms();
  }
  report.temporal_jump = temporal_jump(differences);
  if (!options.flow_out.empty()) write_flow_atomically(options.flow_out, d_ab);
  report.timings_ms.render = render_ms;
  report.timings_ms.encode = encode_ms;
  report.frames = static_cast<int>(times.size());
  report.fps = options.schedule.effective_fps();
  report.output_path = output.string();
  report.output_format = to_string(format);
  for (const fs::path& p : writer->outputs()) {
    std::error_code ec;
    const auto bytes = fs::file_size(p, ec);
    if (!ec) report.output_bytes += static_cast<long long>(bytes);
  }
  report.timings_ms.total = total.lap_ms();
  return report;
}

}  // namespace charanim
