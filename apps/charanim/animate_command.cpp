#include "animate_command.hpp"

#include "extract_command.hpp"

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <string_view>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/pipeline/config.hpp"
#include "progress_bar.hpp"
#include "shared_flags.hpp"

namespace charanim::cli {
namespace fs = std::filesystem;

namespace {

const char* const kIo = "Input and output";
const char* const kPose = "Key poses";
const char* const kFit = "Fit";
const char* const kRender = "Render";
const char* const kSchedule = "Animation schedule";
const char* const kEncode = "Encode";
const char* const kConfig = "Configuration and batch";

bool names_a_folder(const std::string& output) {
  std::error_code ec;
  return !output.empty() && (output.back() == '/' || fs::is_directory(output, ec));
}

CLI::App* add_animate_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "animate", "Animate the character of INPUT: it turns to its mirror image and back.");
  cmd->footer(
      "Examples:\n"
      "  charanim animate wizard.png -o wizard.gif\n"
      "  charanim animate photo.jpg -o frames.png --frames 48 --fps 24 --report report.json\n"
      "  charanim animate sprite.png -o sprite.webp --background transparent --easing smooth\n"
      "  charanim animate photo.jpg -o clip.mp4 --duration 3 --frames 72 --hold 6\n"
      "  charanim animate hero.png -o hero.png --background transparent --sprite-sheet sheet.png\n"
      "  charanim animate a.jpg b.png c.jpg -o out/ --format webp -j 2\n"
      "  charanim animate photo.jpg -o a.gif --save-config run.json   # then:\n"
      "  charanim animate photo.jpg -o b.gif --config run.json --fps 24");
  return cmd;
}

// --config first: CLI11 applies options in the order they are defined, so every flag given on
// the command line overrides the file.
void add_config_flags(CLI::App* cmd, AnimateCli& cli) {
  cmd->add_option("--config", cli.config,
                  "Read every option from this JSON file (written by --save-config); flags given "
                  "on the command line override it")
      ->check(CLI::ExistingFile)
      ->each([&cli](const std::string& path) {
        try {
          load_config_file(path, cli.options);
          // Values the file sets are checked here so that the line names the file.
          if (std::optional<std::string> problem = cli.options.validate()) {
            throw Error(ErrorCode::usage, "'" + path + "': " + *problem);
          }
        } catch (const Error& e) {
          throw CLI::ValidationError(e.what());  // exit 2 with one line; CLI11 adds "--config: "
        }
      })
      ->group(kConfig);
  cmd->add_option("--save-config", cli.save_config,
                  "Write every option used (defaults and the seed included) to this JSON file")
      ->group(kConfig);
  cmd->add_option("-j,--jobs", cli.jobs, "Batch mode: inputs animated at the same time")
      ->capture_default_str()
      ->check(CLI::Range(1, 64))
      ->group(kConfig);
}

void add_io_flags(CLI::App* cmd, AnimateCli& cli) {
  cmd->add_option("INPUT", cli.inputs,
                  "Picture(s) with a character (PNG, JPEG, WebP, TIFF, BMP, GIF, HEIC, AVIF); several inputs "
                  "need -o OUTDIR/")
      ->required()
      ->group(kIo);
  cmd->add_option("-o,--output", cli.output,
                  "Output: OUT.gif, OUT.webp, OUT.mp4, OUT.png (frames OUT-000.png, …), or a "
                  "folder OUTDIR/ for one output per input (not needed with --format null)")
      ->group(kIo);
  cmd->add_option("--report", cli.report,
                  "Write a JSON report of the run (timings, fit, quality, output path, format, "
                  "bytes) to this file; in batch mode an array, one entry per input")
      ->group(kIo);
  add_max_pixels_flag(cmd, cli.options.read, kIo);
  cmd->add_option("--max-memory", cli.options.memory.max_mb,
                  "Refuse a picture whose estimated peak memory is over this many MiB (0 = the "
                  "memory available when it starts)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 40))
      ->group(kIo);
  cmd->add_flag("-q,--quiet", cli.quiet, "No progress bar (there is none without a terminal)")
      ->group(kIo);
  add_seed_flag(cmd, cli.options.seed, kIo);
}

void add_pose_flags(CLI::App* cmd, AnimateCli& cli) {
  cli.part_option = add_part_flag(cmd, cli.part, kPose);
  add_face_model_flag(cmd, cli.options.face.model_path, kPose);
  add_key_pose_flags(cmd, cli.options.second_pose, cli.options.handles, kPose);
  add_extraction_hint_flags(cmd, cli.rect, cli.mask, kPose);
}

std::string check_kernel_count(std::string& v) {
  if (v == "auto") return {};
  try {
    std::size_t used = 0;
    const int n = std::stoi(v, &used);
    if (used == v.size() && n >= 0 && n <= 1000) return {};
  } catch (const std::exception&) {
  }
  return "--kernels must be a count in [0, 1000] or auto, got '" + v + "'";
}

void add_fit_flags(CLI::App* cmd, AnimateCli& cli) {
  cmd->add_option_function<std::string>(
         "--kernels",
         [&cli](const std::string& v) { cli.options.fit.kernels = v == "auto" ? 0 : std::stoi(v); },
         "Kernels in each displacement field: a count (0–1000), or auto (chosen by residual "
         "analysis on held-out anchors)")
      ->default_str(std::to_string(cli.options.fit.kernels))
      ->check(CLI::Validator(check_kernel_count, "N|auto"))
      ->group(kFit);
  add_enum_option(cmd, "--warp", cli.options.warp,
                  "Displacement model: erbf (elliptic kernels, the paper's method), rbf (circular "
                  "kernels, the baseline), mls-rigid, mls-similarity, mls-affine (moving least "
                  "squares) or tps (thin-plate spline); the detail field and fold prevention "
                  "apply to every one",
                  kFit);
  cmd->add_flag("--no-detail", [&cli](std::int64_t) { cli.options.detail = false; },
                "Render with the shape field alone, without the LOESS detail field (ablation)")
      ->group(kFit);
  cmd->add_flag(
         "--fast-fit", [&cli](std::int64_t) { apply_fast_fit(cli.options); },
         "Fit the kernels faster: the circular start only, placement and refinement on 300 "
         "evenly spread anchors, variable projection, at most 10 iterations per refinement")
      ->group(kFit);
  cmd->add_option("--flow-out", cli.options.flow_out,
                  "Write the dense A → B displacement field here (Middlebury .flo)")
      ->group(kIo);
}

void add_render_flags(CLI::App* cmd, AnimateCli& cli) {
  cmd->add_option("--background", cli.options.background.plate,
                  "Plate behind the character: inpaint (the picture with the character's area "
                  "filled with patches of its surroundings; config background.fill = telea for "
                  "a fast diffusion fill), keep (the picture as it is), transparent (alpha in "
                  "WebP/PNG/GIF), #rrggbb, or a picture's path")
      ->capture_default_str()
      ->group(kRender);
}

void add_schedule_flags(CLI::App* cmd, AnimateCli& cli) {
  Schedule& schedule = cli.options.schedule;
  cmd->add_option("--frames", schedule.frames,
                  "Frames in the output, the whole loop and the holds included")
      ->capture_default_str()
      ->check(CLI::Range(2, 100000))
      ->group(kSchedule);
  cli.fps_option = cmd->add_option("--fps", schedule.fps, "Frames per second")
                       ->capture_default_str()
                       ->check(CLI::Range(0.1, 120.0))
                       ->group(kSchedule);
  cmd->add_option("--duration", schedule.duration,
                  "Seconds for the whole output instead of --fps (fps = frames / duration)")
      ->check(CLI::Range(0.001, 86400.0))
      ->excludes(cli.fps_option)
      ->group(kSchedule);
  add_enum_option(cmd, "--loop", schedule.loop,
                  "pingpong (A→B→A, seamless), forward (A→B, looping) or once (A→B, plays once)",
                  kSchedule);
  add_enum_option(cmd, "--easing", schedule.easing,
                  "linear (constant speed) or smooth (eases in and out at each key pose)",
                  kSchedule);
  cmd->add_option("--hold", schedule.hold,
                  "Extra frames showing each key pose still (part of --frames)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000))
      ->group(kSchedule);
}

void add_encode_flags(CLI::App* cmd, AnimateCli& cli) {
  cmd->add_option("--format", cli.format, "Output format, overriding the extension")
      ->check(CLI::IsMember(enum_name_list<OutputFormat>()))
      ->group(kEncode);
  cmd->add_option("--quality", cli.options.writer.quality,
                  "0–100. GIF: libimagequant quality (default 90); WebP: lossy at this quality "
                  "(default lossless); MP4: CRF 51×(100−Q)/100 (default CRF 18)")
      ->check(CLI::Range(0, 100))
      ->group(kEncode);
  add_enum_option(cmd, "--gif-palette", cli.options.writer.gif.palette,
                  "GIF colours: global (one palette for the file) or per-frame", kEncode);
  cmd->add_option("--dither", cli.options.writer.gif.dithering,
                  "GIF Floyd–Steinberg dithering level, 0 (none) to 1 (full)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0))
      ->group(kEncode);
  cmd->add_option("--sprite-sheet", cli.options.writer.sprite_sheet,
                  "Also write the frames as a PNG grid (SHEET.png) and their rectangles "
                  "(SHEET.json)")
      ->group(kEncode);
}

}  // namespace

CLI::App* setup_animate(CLI::App& app, AnimateCli& cli) {
  CLI::App* cmd = add_animate_command(app);
  add_config_flags(cmd, cli);
  add_io_flags(cmd, cli);
  add_pose_flags(cmd, cli);
  add_fit_flags(cmd, cli);
  add_render_flags(cmd, cli);
  add_schedule_flags(cmd, cli);
  add_encode_flags(cmd, cli);
  return cmd;
}

namespace {

struct Job {
  fs::path input;
  fs::path output;
};

// A second pose must have the input's size; said before the input is extracted (seconds), and
// naming the second pose. Pictures whose header cannot be probed are left to the pipeline.
void check_second_pose_size(const fs::path& input, const fs::path& second) {
  const std::optional<ImageHeader> a = read_header(input), b = read_header(second);
  if (!a || !b || (a->width == b->width && a->height == b->height)) return;
  throw Error(ErrorCode::input, "cannot use '" + second.string() + "' as the second pose: it is " +
                                    std::to_string(b->width) + "x" + std::to_string(b->height) +
                                    " but '" + input.string() + "' is " + std::to_string(a->width) +
                                    "x" + std::to_string(a->height) + " (both poses need the same size)");
}

AnimateReport run_one(const AnimateCli& cli, const Job& job, Progress& progress) {
  const AnimateOptions& o = cli.options;
  try {
    if (!o.second_pose.empty()) check_second_pose_size(job.input, o.second_pose);
    // An output folder that is missing or not writable is said now, not after the work.
    if (!job.output.empty() && o.format != OutputFormat::null) AtomicFile probe(job.output);
    return animate_file(job.input, job.output, o, progress);
  } catch (const Error& e) {
    // The one line on stderr names a file: a message naming none of this job's files is about
    // the input ("no character found", "the picture is fully transparent").
    std::vector<std::string> files = {job.input.string(), job.output.string(),
                                      (job.output.parent_path() / job.output.stem()).string(),
                                      o.second_pose.string(),
                                      o.handles.string(), cli.mask, o.writer.sprite_sheet,
                                      o.flow_out.string()};
    if (o.part.mode == PartMode::mask) files.push_back(cli.part);
    if (parse_plate(o.background.plate).kind == PlateKind::image) files.push_back(o.background.plate);
    for (const std::string& f : files) {
      if (!f.empty() && std::string_view(e.what()).find(f) != std::string_view::npos) throw;
    }
    throw Error(e.code(), job.input.string() + ": " + e.what());
  }
}

// The flags that need more than a field: hints read from files, the format, --fps over a
// configured duration, the part.
void apply_command_line(AnimateCli& cli) {
  AnimateOptions& o = cli.options;
  if (!cli.rect.empty()) o.extract.hint_rect = parse_rect(cli.rect);
  if (!cli.mask.empty()) o.extract.hint_mask = read_hint_mask(cli.mask, o.read);
  if (!cli.format.empty()) o.format = parse_output_format(cli.format);
  if (cli.fps_option && cli.fps_option->count() > 0) o.schedule.duration = 0;
  // --part given, or no config file whose part it would override.
  if ((cli.part_option && cli.part_option->count() > 0) || cli.config.empty()) {
    o.part = part_from_argument(cli.part, o.read);
  }
  if (cli.output.empty() && o.format != OutputFormat::null) {
    throw Error(ErrorCode::usage, "animate: -o OUTPUT is required (except with --format null)");
  }
  ensure_valid(o);
}

// Batch mode: OUTDIR/<stem>.<ext> for every input, the folder made when -o ends in '/'.
std::vector<Job> batch_jobs(const AnimateCli& cli) {
  if (!cli.options.flow_out.empty()) {
    throw Error(ErrorCode::usage, "--flow-out takes one input (it names one file)");
  }
  const fs::path folder = cli.output;
  std::error_code ec;
  if (!folder.empty() && !fs::is_directory(folder, ec)) {
    if (cli.output.back() != '/') {
      throw Error(ErrorCode::usage, "several inputs need -o to be a folder (end it with '/')");
    }
    fs::create_directories(folder, ec);
    if (ec)
      throw Error(ErrorCode::input,
                  "cannot create folder '" + folder.string() + "': " + ec.message());
  }
  const std::string ext = extension_of(cli.options.format.value_or(OutputFormat::gif));
  std::map<fs::path, fs::path> seen;
  std::vector<Job> jobs;
  for (const std::string& in : cli.inputs) {
    const fs::path out = folder / (fs::path(in).stem().string() + ext);
    if (auto [it, fresh] = seen.emplace(out, in); !fresh) {
      throw Error(ErrorCode::usage, "inputs '" + it->second.string() + "' and '" + in +
                                        "' would both write '" + out.string() + "'");
    }
    jobs.push_back({in, out});
  }
  return jobs;
}

// The report, the saved config and the flow file must not be an input or an output.
void check_side_files(const AnimateCli& cli, const std::vector<Job>& jobs) {
  for (const Job& job : jobs) {
    for (const std::string& side : {cli.report, cli.save_config, cli.options.flow_out.string()}) {
      if (side.empty()) continue;
      ensure_not_same_file(job.input, side);
      if (!job.output.empty()) ensure_not_same_file(job.output, side);
    }
  }
}

// The report's warnings, one line each on stderr, naming the input.
void say_warnings(const AnimateReport& report, ProgressBar& bar) {
  for (const std::string& w : report.warnings)
    bar.message("charanim: warning: " + report.input_path + ": " + w);
}

// Batch: inputs animated by `cli.jobs` threads; a failure on one input is said in one line and
// the others still run.
class BatchRun {
 public:
  BatchRun(const AnimateCli& cli, const std::vector<Job>& jobs, bool show)
      : cli_(cli), jobs_(jobs), entries_(jobs.size()), bar_(show) {}

  // The entries, in the order of the inputs.
  std::vector<BatchEntry> run() {
    bar_.begin_stage("animate", static_cast<int>(jobs_.size()));
    const int threads = std::min<int>(cli_.jobs, static_cast<int>(jobs_.size()));
    if (threads > 1) build_lab_tables();
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back([this] { work(); });
    work();
    for (std::thread& t : pool) t.join();
    bar_.end_stage();
    return std::move(entries_);
  }

 private:
  // OpenCV 4.6 builds its BGR → Lab tables on first use without a lock (color_lab.cpp,
  // initLabTabs): workers that extract at the same time would each build them and all but one
  // set would leak (found by LeakSanitizer). Built once, before the workers start.
  static void build_lab_tables() {
    cv::Mat lab;
    cv::cvtColor(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(0)), lab, cv::COLOR_BGR2Lab);
  }

  void work() {
    for (std::size_t i = next_++; i < jobs_.size(); i = next_++) {
      BatchEntry entry = animate_one(jobs_[i]);
      std::lock_guard<std::mutex> lock(mutex_);
      // Most messages name their file already; the input is named once either way.
      if (!entry.report) {
        const bool named = entry.error.find(entry.input) != std::string::npos;
        bar_.message("charanim: " + (named ? entry.error : entry.input + ": " + entry.error));
      } else if (!cli_.quiet) {
        say_warnings(*entry.report, bar_);
      }
      entries_[i] = std::move(entry);
      bar_.step(++done_);
    }
  }

  BatchEntry animate_one(const Job& job) const {
    BatchEntry entry;
    entry.input = job.input.string();
    try {
      NullProgress quiet;
      entry.report = run_one(cli_, job, quiet);
      return entry;
    } catch (const Error& e) {
      entry.exit_code = e.exit_code();
      entry.error = one_line(e.what());
    } catch (const std::exception& e) {
      entry.exit_code = static_cast<int>(ErrorCode::internal);
      entry.error = one_line(std::string("internal error: ") + e.what());
    }
    return entry;
  }

  const AnimateCli& cli_;
  const std::vector<Job>& jobs_;
  std::vector<BatchEntry> entries_;
  ProgressBar bar_;
  std::atomic<std::size_t> next_{0};
  std::mutex mutex_;
  int done_ = 0;
};

}  // namespace

int run_animate(AnimateCli& cli) {
  apply_command_line(cli);
  const bool batch = cli.inputs.size() > 1 || names_a_folder(cli.output);
  const std::vector<Job> jobs =
      batch ? batch_jobs(cli) : std::vector<Job>{{cli.inputs.front(), cli.output}};
  check_side_files(cli, jobs);
  if (!cli.save_config.empty()) save_config_file(cli.save_config, cli.options);

  const bool show = !cli.quiet && ProgressBar::stderr_is_terminal();
  if (!batch) {
    ProgressBar progress(show);
    const AnimateReport report = run_one(cli, jobs.front(), progress);
    if (!cli.quiet) say_warnings(report, progress);
    if (!cli.report.empty()) write_file_atomic(cli.report, to_json(report));
    return 0;
  }
  const std::vector<BatchEntry> entries = BatchRun(cli, jobs, show).run();
  if (!cli.report.empty()) write_file_atomic(cli.report, to_json(entries));
  for (const BatchEntry& e : entries)
    if (e.exit_code != 0) return e.exit_code;  // the first failed input's exit code
  return 0;
}

}  // namespace charanim::cli
