// charanim: animate the character in a single still picture.
// The CLI only parses arguments into the library's options and calls the pipeline.

#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "charanim/core/error.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/pipeline/animate.hpp"
#include "charanim/version.hpp"
#include "progress_bar.hpp"

namespace charanim::cli {
namespace {

struct AnimateCli {
  std::string input;
  std::string output;
  std::string report;
  std::string format;
  bool quiet = false;
  AnimateOptions options;
};

void setup_animate(CLI::App& app, AnimateCli& cli) {
  CLI::App* cmd = app.add_subcommand(
      "animate", "Animate the character of INPUT: it turns to its mirror image and back.");
  cmd->footer(
      "Examples:\n"
      "  charanim animate wizard.png -o wizard.gif\n"
      "  charanim animate photo.jpg -o frames.png --frames 48 --fps 24 --report report.json");
  cmd->add_option("INPUT", cli.input, "Picture with a character (PNG, JPEG, BMP, TIFF, WebP)")
      ->required()
      ->group("Input and output");
  cmd->add_option("-o,--output", cli.output,
                  "Output file: OUT.gif (animated GIF) or OUT.png (frames OUT-000.png, …)")
      ->required()
      ->group("Input and output");
  cmd->add_option("--format", cli.format, "Output format, overriding the extension: gif|png")
      ->check(CLI::IsMember({"gif", "png"}))
      ->group("Input and output");
  cmd->add_option("--report", cli.report, "Write a JSON report of the run to this file")
      ->group("Input and output");
  cmd->add_option("--max-pixels", cli.options.read.max_pixels,
                  "Refuse pictures with more pixels than this (checked before decoding)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40))
      ->group("Input and output");
  cmd->add_option("--kernels", cli.options.fit.kernels,
                  "Number of Gaussian kernels in each displacement field")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000))
      ->group("Fit");
  cmd->add_option("--frames", cli.options.schedule.frames,
                  "Frames in the output, the whole ping-pong loop A→B→A included")
      ->capture_default_str()
      ->check(CLI::Range(2, 100000))
      ->group("Animation");
  cmd->add_option("--fps", cli.options.schedule.fps, "Frames per second")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 120.0))
      ->group("Animation");
  cmd->add_option("--seed", cli.options.seed, "Seed for every random choice (same seed, same bytes)")
      ->capture_default_str()
      ->group("Animation");
  cmd->add_flag("-q,--quiet", cli.quiet, "No progress bar")->group("Input and output");
}

int run_animate(AnimateCli& cli) {
  if (!cli.format.empty()) cli.options.format = parse_output_format(cli.format);
  if (!cli.report.empty()) {
    ensure_not_same_file(cli.input, cli.report);
    ensure_not_same_file(cli.output, cli.report);
  }
  ProgressBar progress(!cli.quiet && ProgressBar::stderr_is_terminal());
  const AnimateReport report = animate_file(cli.input, cli.output, cli.options, progress);
  if (!cli.report.empty()) write_file_atomic(cli.report, to_json(report));
  return 0;
}

extern "C" void on_signal(int signal) {
  remove_pending_temporaries();
  ::_exit(128 + signal);
}

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

}  // namespace
}  // namespace charanim::cli

int main(int argc, char** argv) {
  using namespace charanim;
  using namespace charanim::cli;
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  CLI::App app("charanim " + std::string(kVersion) +
               ": animate the character in a single still picture (no rigging, no model, no GPU)");
  app.set_version_flag("--version", std::string(kVersion));
  app.require_subcommand(1);
  app.footer("Run 'charanim SUBCOMMAND --help' for a subcommand's options.\n"
             "Exit codes: 0 ok, 1 internal error, 2 usage, 3 unreadable or invalid input, "
             "4 no character found.");
  AnimateCli animate;
  setup_animate(app, animate);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::CallForVersion&) {
    std::cout << kVersion << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << "charanim: " << one_line(e.what()) << "\n";
    return static_cast<int>(ErrorCode::usage);
  }

  try {
    if (app.got_subcommand("animate")) return run_animate(animate);
    return static_cast<int>(ErrorCode::usage);
  } catch (const Error& e) {
    std::cerr << "charanim: " << one_line(e.what()) << "\n";
    return e.exit_code();
  } catch (const cv::Exception& e) {
    std::cerr << "charanim: internal error (OpenCV): " << one_line(e.what()) << "\n";
    return static_cast<int>(ErrorCode::internal);
  } catch (const std::exception& e) {
    std::cerr << "charanim: internal error: " << one_line(e.what()) << "\n";
    return static_cast<int>(ErrorCode::internal);
  }
}
