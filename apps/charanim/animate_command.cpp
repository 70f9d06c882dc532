#include "animate_command.hpp"

#include "extract_command.hpp"

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <string_view>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/io/atomic_file.hpp"
#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/pipeline/config.hpp"
#include "progress_bar.hpp"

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

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

bool names_a_folder(const std::string& output) {
  std::error_code ec;
  return !output.empty() && (output.back() == '/' || fs::is_directory(output, ec));
}

}  // namespace

CLI::App* setup_animate(CLI::App& app, AnimateCli& cli) {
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

  // Loaded first: CLI11 applies options in the order they are defined, so every flag given on
  // the command line overrides the file.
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

  cmd->add_option("INPUT", cli.inputs,
                  "Picture(s) with a character (PNG, JPEG, BMP, TIFF, WebP); several inputs "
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
  cmd->add_option("--max-pixels", cli.options.read.max_pixels,
                  "Refuse pictures with more pixels than this (checked before decoding)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40))
      ->group(kIo);
  cmd->add_option("--max-memory", cli.options.memory.max_mb,
                  "Refuse a picture whose estimated peak memory is over this many MiB (0 = the "
                  "memory available when it starts)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 40))
      ->group(kIo);
  cmd->add_flag("-q,--quiet", cli.quiet, "No progress bar (there is none without a terminal)")
      ->group(kIo);
  cmd->add_option("--seed", cli.options.seed, "Seed for every random choice (same seed, same bytes)")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            // CLI11 would wrap "-1" to 2^64 − 1 and clamp numbers beyond 64 bits.
            const bool digits = !v.empty() && v.size() <= 20 &&
                                v.find_first_not_of("0123456789") == std::string::npos;
            if (digits && (v.size() < 20 || v <= "18446744073709551615")) return {};
            return "--seed must be a whole number in [0, 18446744073709551615], got '" + v + "'";
          },
          "UINT64"))
      ->group(kIo);

  cli.part_option =
      cmd->add_option("--part", cli.part,
                      "Moving part mirrored by key pose B: auto (a detected face's head, else "
                      "the silhouette above a clear neck, else the whole character), whole, "
                      "x,y,w,h, or a mask picture (white = part)")
          ->capture_default_str()
          ->group(kPose);
  CLI::Option* second = cmd->add_option("--second-pose", cli.options.second_pose,
                                        "Second picture of the character in another pose (same "
                                        "size) instead of the mirror")
                            ->group(kPose);
  cmd->add_option("--handles", cli.options.handles,
                  "Handles JSON [{\"from\":[x,y],\"to\":[x,y]}, …] in the picture's pixels: key "
                  "pose B is the picture deformed by them")
      ->excludes(second)
      ->group(kPose);

  cmd->add_option("--rect", cli.rect,
                  "Rectangle x,y,w,h around the character (replaces the automatic box)")
      ->group(kPose);
  cmd->add_option("--mask", cli.mask,
                  "Rough mask of the character (white = character), same size as INPUT")
      ->excludes("--rect")
      ->group(kPose);
  cmd->add_option_function<std::string>(
         "--kernels",
         [&cli](const std::string& v) { cli.options.fit.kernels = v == "auto" ? 0 : std::stoi(v); },
         "Kernels in each displacement field: a count (0–1000), or auto (chosen by residual "
         "analysis on held-out anchors)")
      ->default_str(std::to_string(cli.options.fit.kernels))
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            if (v == "auto") return {};
            try {
              std::size_t used = 0;
              const int n = std::stoi(v, &used);
              if (used == v.size() && n >= 0 && n <= 1000) return {};
            } catch (const std::exception&) {
            }
            return "--kernels must be a count in [0, 1000] or auto, got '" + v + "'";
          },
          "N|auto"))
      ->group(kFit);
  cmd->add_option_function<std::string>(
         "--warp", [&cli](const std::string& v) { cli.options.warp = parse_deformer_kind(v); },
         "Displacement model: erbf (elliptic kernels, the paper's method), rbf (circular "
         "kernels, the baseline), mls-rigid, mls-similarity, mls-affine (moving least squares) or "
         "tps (thin-plate spline); the detail field and fold prevention apply to every one")
      ->default_str(to_string(cli.options.warp))
      ->check(CLI::IsMember({"erbf", "rbf", "mls-rigid", "mls-similarity", "mls-affine", "tps"}))
      ->group(kFit);

  cmd->add_flag("--no-detail", [&cli](std::int64_t) { cli.options.detail = false; },
                "Render with the shape field alone, without the LOESS detail field (ablation)")
      ->group(kFit);
  cmd->add_flag(
         "--fast-fit",
         [&cli](std::int64_t) {
           const ErbfOptions fast = ErbfOptions::fast();
           ErbfOptions& fit = cli.options.fit;
           fit.circular_start = fast.circular_start;
           fit.elliptic_start = fast.elliptic_start;
           fit.refine_anchors = fast.refine_anchors;
           fit.max_iterations = fast.max_iterations;
           fit.variable_projection = fast.variable_projection;
         },
         "Fit the kernels faster: the circular start only, placement and refinement on 300 "
         "evenly spread anchors, variable projection, at most 10 iterations per refinement")
      ->group(kFit);
  cmd->add_option("--flow-out", cli.options.flow_out,
                  "Write the dense A → B displacement field here (Middlebury .flo)")
      ->group(kIo);

  cmd->add_option("--background", cli.options.background.plate,
                  "Plate behind the character: inpaint (the picture with the character's area "
                  "filled with patches of its surroundings; config background.fill = telea for "
                  "a fast diffusion fill), keep (the picture as it is), transparent (alpha in "
                  "WebP/PNG/GIF), #rrggbb, or a picture's path")
      ->capture_default_str()
      ->group(kRender);

  cmd->add_option("--frames", cli.options.schedule.frames,
                  "Frames in the output, the whole loop and the holds included")
      ->capture_default_str()
      ->check(CLI::Range(2, 100000))
      ->group(kSchedule);
  cli.fps_option = cmd->add_option("--fps", cli.options.schedule.fps, "Frames per second")
                       ->capture_default_str()
                       ->check(CLI::Range(0.1, 120.0))
                       ->group(kSchedule);
  cmd->add_option("--duration", cli.options.schedule.duration,
                  "Seconds for the whole output instead of --fps (fps = frames / duration)")
      ->check(CLI::Range(0.001, 86400.0))
      ->excludes(cli.fps_option)
      ->group(kSchedule);
  cmd->add_option("--loop", cli.options.schedule.loop,
                  "pingpong (A→B→A, seamless), forward (A→B, looping) or once (A→B, plays once)")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, LoopMode>{{"pingpong", LoopMode::pingpong},
                                          {"forward", LoopMode::forward},
                                          {"once", LoopMode::once}})
                     .description(""))
      ->type_name("pingpong|forward|once")
      ->default_str("pingpong")
      ->group(kSchedule);
  cmd->add_option("--easing", cli.options.schedule.easing,
                  "linear (constant speed) or smooth (eases in and out at each key pose)")
      ->transform(CLI::CheckedTransformer(std::map<std::string, Easing>{
          {"linear", Easing::linear}, {"smooth", Easing::smooth}}).description(""))
      ->type_name("linear|smooth")
      ->default_str("linear")
      ->group(kSchedule);
  cmd->add_option("--hold", cli.options.schedule.hold,
                  "Extra frames showing each key pose still (part of --frames)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000))
      ->group(kSchedule);

  cmd->add_option("--format", cli.format, "Output format, overriding the extension")
      ->check(CLI::IsMember({"gif", "webp", "mp4", "png", "null"}))
      ->group(kEncode);
  cmd->add_option("--quality", cli.options.writer.quality,
                  "0–100. GIF: libimagequant quality (default 90); WebP: lossy at this quality "
                  "(default lossless); MP4: CRF 51×(100−Q)/100 (default CRF 18)")
      ->check(CLI::Range(0, 100))
      ->group(kEncode);
  cmd->add_option("--gif-palette", cli.options.writer.gif.palette,
                  "GIF colours: global (one palette for the file) or per-frame")
      ->transform(CLI::CheckedTransformer(std::map<std::string, GifPalette>{
          {"global", GifPalette::global}, {"per-frame", GifPalette::per_frame}}).description(""))
      ->type_name("global|per-frame")
      ->default_str("global")
      ->group(kEncode);
  cmd->add_option("--dither", cli.options.writer.gif.dithering,
                  "GIF Floyd–Steinberg dithering level, 0 (none) to 1 (full)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0))
      ->group(kEncode);
  cmd->add_option("--sprite-sheet", cli.options.writer.sprite_sheet,
                  "Also write the frames as a PNG grid (SHEET.png) and their rectangles "
                  "(SHEET.json)")
      ->group(kEncode);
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

}  // namespace

int run_animate(AnimateCli& cli) {
  if (!cli.rect.empty()) cli.options.extract.hint_rect = parse_rect(cli.rect);
  if (!cli.mask.empty()) cli.options.extract.hint_mask = read_hint_mask(cli.mask, cli.options.read);
  if (!cli.format.empty()) cli.options.format = parse_output_format(cli.format);
  if (cli.fps_option && cli.fps_option->count() > 0) cli.options.schedule.duration = 0;
  if (cli.part_option && cli.part_option->count() > 0) {
    cli.options.part = part_from_argument(cli.part, cli.options.read);
  } else if (cli.config.empty()) {
    cli.options.part = part_from_argument(cli.part, cli.options.read);
  }
  const bool null_output = cli.options.format == OutputFormat::null;
  if (cli.output.empty() && !null_output) {
    throw Error(ErrorCode::usage, "animate: -o OUTPUT is required (except with --format null)");
  }
  ensure_valid(cli.options);

  // One job per input: the output itself, or OUTDIR/<stem>.<ext> in batch mode.
  const bool batch = cli.inputs.size() > 1 || names_a_folder(cli.output);
  if (batch && !cli.options.flow_out.empty()) {
    throw Error(ErrorCode::usage, "--flow-out takes one input (it names one file)");
  }
  std::vector<Job> jobs;
  if (batch) {
    const fs::path folder = cli.output;
    std::error_code ec;
    if (!folder.empty() && !fs::is_directory(folder, ec)) {
      if (cli.output.back() != '/') {
        throw Error(ErrorCode::usage, "several inputs need -o to be a folder (end it with '/')");
      }
      fs::create_directories(folder, ec);
      if (ec) throw Error(ErrorCode::input, "cannot create folder '" + folder.string() + "': " + ec.message());
    }
    const std::string ext = extension_of(cli.options.format.value_or(OutputFormat::gif));
    std::map<fs::path, fs::path> seen;
    for (const std::string& in : cli.inputs) {
      const fs::path out = folder / (fs::path(in).stem().string() + ext);
      if (auto [it, fresh] = seen.emplace(out, in); !fresh) {
        throw Error(ErrorCode::usage, "inputs '" + it->second.string() + "' and '" + in +
                                          "' would both write '" + out.string() + "'");
      }
      jobs.push_back({in, out});
    }
  } else {
    jobs.push_back({cli.inputs.front(), cli.output});
  }
  for (const Job& job : jobs) {
    for (const std::string& side : {cli.report, cli.save_config, cli.options.flow_out.string()}) {
      if (side.empty()) continue;
      ensure_not_same_file(job.input, side);
      if (!job.output.empty()) ensure_not_same_file(job.output, side);
    }
  }
  if (!cli.save_config.empty()) save_config_file(cli.save_config, cli.options);

  const bool show = !cli.quiet && ProgressBar::stderr_is_terminal();
  if (!batch) {
    ProgressBar progress(show);
    const AnimateReport report = run_one(cli, jobs.front(), progress);
    if (!cli.report.empty()) write_file_atomic(cli.report, to_json(report));
    return 0;
  }

  // Batch: a failure on one input is reported in one line and the others still run.
  std::vector<nlohmann::ordered_json> entries(jobs.size());
  std::vector<int> codes(jobs.size(), 0);
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  int done = 0;
  ProgressBar bar(show);
  bar.begin_stage("animate", static_cast<int>(jobs.size()));
  const auto worker = [&] {
    for (std::size_t i = next++; i < jobs.size(); i = next++) {
      NullProgress quiet;
      nlohmann::ordered_json entry;
      int code = 0;
      std::string message;
      try {
        entry = nlohmann::ordered_json::parse(to_json(run_one(cli, jobs[i], quiet)));
      } catch (const Error& e) {
        code = e.exit_code();
        message = e.what();
      } catch (const std::exception& e) {
        code = static_cast<int>(ErrorCode::internal);
        message = std::string("internal error: ") + e.what();
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (code != 0) {
        entry = {{"input", jobs[i].input.string()}, {"error", one_line(message)}, {"exit_code", code}};
        bar.message("charanim: " + jobs[i].input.string() + ": " + one_line(message));
      }
      entries[i] = std::move(entry);
      codes[i] = code;
      bar.step(++done);
    }
  };
  const int threads = std::min<int>(cli.jobs, static_cast<int>(jobs.size()));
  if (threads > 1) {
    // OpenCV 4.6 builds its BGR → Lab tables on first use without a lock (color_lab.cpp,
    // initLabTabs): workers that extract at the same time would each build them and all but
    // one set would leak (found by LeakSanitizer). Built here, once, before the workers start.
    cv::Mat lab;
    cv::cvtColor(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(0)), lab, cv::COLOR_BGR2Lab);
  }
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  bar.end_stage();

  if (!cli.report.empty()) {
    nlohmann::ordered_json all = nlohmann::ordered_json::array();
    for (auto& e : entries) all.push_back(std::move(e));
    write_file_atomic(cli.report, all.dump(2) + "\n");
  }
  for (int c : codes)
    if (c != 0) return c;  // the first failed input's exit code
  return 0;
}

}  // namespace charanim::cli
