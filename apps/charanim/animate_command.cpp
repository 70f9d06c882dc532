#include "animate_command.hpp"

#include "charanim/io/atomic_file.hpp"
#include "progress_bar.hpp"

namespace charanim::cli {

CLI::App* setup_animate(CLI::App& app, AnimateCli& cli) {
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
  return cmd;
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

}  // namespace charanim::cli
