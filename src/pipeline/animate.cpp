#include "charanim/pipeline/animate.hpp"

#include <chrono>
#include <filesystem>
#include <future>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "animate_prepared.hpp"
#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/pipeline/fields.hpp"
#include "charanim/pipeline/prepare.hpp"
#include "charanim/render/frame_renderer.hpp"
#include "charanim/render/quality.hpp"
#include "charanim/version.hpp"
#include "charanim/warp/fold_guard.hpp"
#include "stopwatch.hpp"

namespace charanim {
namespace fs = std::filesystem;

std::optional<std::string> AnimateOptions::validate() const {
  return first_problem({read.validate(), memory.validate(), extract.validate(), part.validate(),
                        face.validate(), correspond.validate(), fit.validate(), mls.validate(),
                        tps.validate(), loess.validate(), schedule.validate(), writer.validate(),
                        background.validate(), folds.validate(), inverse.validate()});
}

namespace {

// D_AB as a Middlebury .flo (cv::writeOpticalFlow), written to a temporary file and renamed.
void write_flow_atomically(const fs::path& path, const cv::Mat& flow) {
  AtomicFile file(path);
  if (!cv::writeOpticalFlow(file.temp_path().string(), flow)) {
    throw Error(ErrorCode::input, "cannot write the flow file " + path.string());
  }
  file.commit();
}

// The output format (from the options or the extension), refused early when it cannot carry a
// transparent plate.
OutputFormat output_format(const fs::path& output, const AnimateOptions& options,
                           const PlateSpec& plate) {
  const OutputFormat format = options.format ? *options.format : format_from_path(output);
  if (plate.kind == PlateKind::transparent && format == OutputFormat::mp4) {
    throw Error(ErrorCode::usage, "MP4 (H.264) has no alpha channel: use --background with a "
                                  "colour or a picture, or write .webp or .png for transparency");
  }
  return format;
}

// A picture with a background of its own transparency (a sprite: the matte is its alpha
// channel) keeps it under the default plate: what lies under its transparent pixels is no
// background to inpaint from. MP4 has no alpha: there the plate is inpainted as for any picture.
bool keeps_own_transparency(const Preparation& prep, const PlateSpec& plate, OutputFormat format) {
  return plate.kind == PlateKind::inpaint && prep.matte.source == "alpha-channel" &&
         format != OutputFormat::mp4;
}

cv::Mat background_plate(const Preparation& prep, const fs::path& output,
                         const AnimateOptions& options, const PlateSpec& plate_spec) {
  if (plate_spec.kind == PlateKind::transparent) return cv::Mat::zeros(prep.image.size(), CV_8UC4);
  cv::Mat plate_picture;
  if (plate_spec.kind == PlateKind::image) {
    ensure_not_same_file(plate_spec.path, output);
    plate_picture = read_image(plate_spec.path, options.read).bgr;
  }
  return make_background_plate(prep.image.bgr, prep.matte.alpha, options.background, plate_picture);
}

// Quality figures (METRICS.md): fold-over of both fields at the rendered times, ghosting of the
// two warped layers at t = ½ against a plain cross-dissolve of the unwarped poses.
void measure_quality(const KeyPoses& poses, const DisplacementFields& fields,
                     const FrameRenderer& renderer, const std::vector<double>& times,
                     AnimateReport& report) {
  std::vector<double> back_times;
  for (double t : times) back_times.push_back(1 - t);
  const double fold_ab = foldover_fraction(fields.d_ab, poses.a.alpha > 0, times);
  const double fold_ba = foldover_fraction(fields.d_ba, poses.b.alpha > 0, back_times);
  report.foldover_fraction = std::max(fold_ab, fold_ba);
  const WarpedLayers mid = renderer.warp(0.5);
  const WarpedLayers ends{renderer.warp(0.0).a, renderer.warp(1.0).b};
  const double g = layer_ghosting(mid.a, mid.b);
  const double c = layer_ghosting(ends.a, ends.b);
  if (g >= 0) report.ghosting_mid = g;
  if (c >= 0) report.crossdissolve_ghosting_mid = c;
}

std::unique_ptr<AnimationWriter> open_writer(const fs::path& output, OutputFormat format,
                                             const AnimateOptions& options, cv::Size size,
                                             bool transparent, int frames,
                                             const FrameRenderer& renderer,
                                             const WriterFactory& make_writer) {
  AnimationSpec spec;
  spec.size = size;
  spec.fps = options.schedule.effective_fps();
  spec.loop_count = options.schedule.loop_count();
  spec.transparent = transparent;
  spec.frames = frames;
  std::unique_ptr<AnimationWriter> writer =
      make_writer ? make_writer(spec) : open_animation_writer(output, format, spec, options.writer);
  if (format == OutputFormat::gif && options.writer.gif.palette == GifPalette::global) {
    // One palette for the whole GIF: sample both key poses and the half-way frame.
    for (double t : {0.0, 0.5, 1.0}) writer->add_palette_sample(renderer.render(t, t));
  }
  return writer;
}

// Renders and pushes every frame, then finishes the file; fills the render and encode timings
// and the temporal jump.
void render_frames(const FrameRenderer& renderer, const std::vector<double>& times,
                   AnimationWriter& writer, Progress& progress, AnimateReport& report) {
  double render_ms = 0, encode_ms = 0;
  std::vector<double> differences;
  cv::Mat frame, previous;  // two buffers, swapped: no allocation per frame
  ProgressStage stage(progress, "render", static_cast<int>(times.size()));
  Stopwatch frame_clock;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    renderer.render_into(t, t, frame);
    render_ms += frame_clock.lap_ms();
    writer.push(frame);
    encode_ms += frame_clock.lap_ms();
    if (i > 0) differences.push_back(mean_abs_difference(previous, frame));
    std::swap(frame, previous);
    frame_clock.lap_ms();
    stage.step(static_cast<int>(i + 1));
  }
  Stopwatch finish_clock;
  writer.finish();
  encode_ms += finish_clock.lap_ms();
  report.temporal_jump = temporal_jump(differences);
  report.timings_ms.render = render_ms;
  report.timings_ms.encode = encode_ms;
}

void report_output(const fs::path& output, OutputFormat format, const AnimationWriter& writer,
                   AnimateReport& report) {
  report.output_path = output.string();
  report.output_format = to_string(format);
  for (const fs::path& p : writer.outputs()) {
    std::error_code ec;
    const auto bytes = fs::file_size(p, ec);
    if (!ec) report.output_bytes += static_cast<long long>(bytes);
  }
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

AnimateReport animate_prepared(const std::string& input_name, const fs::path& output,
                               const WriterFactory& make_writer, const AnimateOptions& options,
                               Progress& progress, const PrepareStages& prepare) {
  ensure_valid(options);
  PlateSpec plate_spec = parse_plate(options.background.plate);
  // A writer of the caller's gets the frames the PNG frames would be.
  const OutputFormat format =
      make_writer ? OutputFormat::png : output_format(output, options, plate_spec);

  AnimateReport report;
  report.version = kVersion;
  report.input_path = input_name;
  Stopwatch total;
  const Preparation prep = prepare(report);
  report.orientation = prep.image.orientation;
  if (keeps_own_transparency(prep, plate_spec, format)) plate_spec.kind = PlateKind::transparent;
  // The plate needs only the picture and its matte: it is filled while the fields are fitted.
  std::future<cv::Mat> plate = std::async(std::launch::async, background_plate, std::cref(prep),
                                          std::cref(output), std::cref(options), plate_spec);
  const DisplacementFields fields = make_fields(prep, options, options.warp, progress, report);
  if (!options.flow_out.empty()) ensure_not_same_file(options.flow_out, output);

  const FrameRenderer renderer(prep.poses, fields.d_ab, fields.d_ba, plate.get(), options.inverse);
  const std::vector<double> times = schedule_times(options.schedule);
  measure_quality(prep.poses, fields, renderer, times, report);

  const std::unique_ptr<AnimationWriter> writer = open_writer(
      output, format, options, prep.image.size(), plate_spec.kind == PlateKind::transparent,
      static_cast<int>(times.size()), renderer, make_writer);
  render_frames(renderer, times, *writer, progress, report);
  if (!options.flow_out.empty()) write_flow_atomically(options.flow_out, fields.d_ab);
  report.frames = static_cast<int>(times.size());
  report.fps = options.schedule.effective_fps();
  report_output(output, format, *writer, report);
  report.timings_ms.total = total.lap_ms();
  return report;
}

AnimateReport animate_file(const fs::path& input, const fs::path& output,
                           const AnimateOptions& options, Progress& progress) {
  ensure_valid(options);
  ensure_not_same_file(input, output);
  if (!options.flow_out.empty()) ensure_not_same_file(input, options.flow_out);
  return animate_prepared(input.string(), output, {}, options, progress,
                          [&](AnimateReport& report) {
                            return prepare_poses(input, output, options, progress, report);
                          });
}

}  // namespace charanim
