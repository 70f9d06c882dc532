#include "compare_command.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/io/image_io.hpp"
#include "progress_bar.hpp"
#include "shared_flags.hpp"

namespace charanim::cli {
namespace {

bool ends_with_png(std::string path) {
  for (char& c : path) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".png") == 0;
}

}  // namespace

CLI::App* setup_compare(CLI::App& app, CompareCli& cli) {
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Run the same key poses and anchors through every deformer (erbf, rbf, mls-rigid, "
      "mls-similarity, mls-affine, tps, each with LOESS detail, and erbf without it) and write a "
      "sheet of their middle frames, labelled with their figures.");
  cmd->footer(
      "Examples:\n"
      "  charanim compare portrait.jpg -o sheet.png --report compare.json\n"
      "  charanim compare a.png --second-pose b.png --truth a_to_b.flow.png -o sheet.png");
  const char* kIo = "Input and output";
  const char* kPose = "Key pose B";
  cmd->add_option("INPUT", cli.input, "Picture with a character (PNG, JPEG, WebP, TIFF, BMP, GIF, HEIC, AVIF)")
      ->required()
      ->group(kIo);
  cmd->add_option("-o,--output", cli.output, "Sheet to write (PNG): one labelled middle frame per deformer")
      ->required()
      ->group(kIo);
  cmd->add_option("--report", cli.report,
                  "Write a JSON report to this file: `deformers`, one object per deformer with its "
                  "name and figures (ghosting, ratio, fold-over, temporal jump, fit rms, ms, EPE)")
      ->group(kIo);
  add_max_pixels_flag(cmd, cli.options.animate.read, kIo);
  cmd->add_option("--sequence-frames", cli.options.sequence_frames,
                  "Frames rendered (not written) per deformer for the temporal jump")
      ->capture_default_str()
      ->check(CLI::Range(3, 240))
      ->group(kIo);
  cmd->add_flag("-q,--quiet", cli.quiet, "Print nothing on success (and no progress bar)")->group(kIo);
  add_part_flag(cmd, cli.part, kPose);
  add_face_model_flag(cmd, cli.options.animate.face.model_path, kPose);
  add_key_pose_flags(cmd, cli.options.animate.second_pose, cli.options.animate.handles, kPose,
                     "adds the reconstruction L1 and DIS beside");
  cmd->add_option("--truth", cli.options.truth,
                  "True A → B flow (KITTI 16-bit PNG) for the EPE of every deformer and of DIS "
                  "(needs --second-pose)")
      ->group(kPose);
  return cmd;
}

int run_compare(CompareCli& cli) {
  if (!ends_with_png(cli.output)) {
    throw Error(ErrorCode::usage, "compare: the sheet -o must be a .png file, got '" + cli.output + "'");
  }
  ensure_not_same_file(cli.input, cli.output);
  if (!cli.report.empty()) {
    ensure_not_same_file(cli.input, cli.report);
    ensure_not_same_file(cli.output, cli.report);
  }
  for (const std::filesystem::path& p :
       {cli.options.animate.second_pose, cli.options.animate.handles, cli.options.truth}) {
    if (!p.empty()) ensure_not_same_file(p, cli.output);
  }
  cli.options.animate.part = part_from_argument(cli.part, cli.options.animate.read);
  ensure_valid(cli.options);
  // The outputs go to temporary files first (a missing folder is said before the work) and are
  // renamed into place together at the end: a failure leaves none of them.
  AtomicFile sheet_file(cli.output);
  std::optional<AtomicFile> report_file;
  if (!cli.report.empty()) report_file.emplace(cli.report);

  ProgressBar progress(!cli.quiet && ProgressBar::stderr_is_terminal());
  const CompareResult result = [&] {
    try {
      return compare_deformers(cli.input, cli.options, progress);
    } catch (const Error& e) {
      throw Error(e.code(), cli.input + ": " + e.what());  // name the file in the one line
    }
  }();
  write_png(sheet_file, compare_sheet(result, cli.options.cell_width));
  if (report_file) report_file->write(to_json(result));
  sheet_file.commit();
  if (report_file) report_file->commit();
  if (!cli.quiet) {
    std::printf("%s: %d anchors, part %s\n", cli.output.c_str(), result.shared.anchors,
                result.shared.part.c_str());
    std::printf("%-18s %8s %9s %7s %8s %9s\n", "deformer", "ratio", "foldover", "jump", "rms px",
                "ms");
    for (const DeformerComparison& d : result.deformers) {
      if (!d.error.empty()) {
        std::printf("%-18s failed: %s\n", d.name.c_str(), d.error.c_str());
        continue;
      }
      std::printf("%-18s %8.3f %9.4f %7.2f %8.2f %9.0f\n", d.name.c_str(), d.ratio.value_or(NAN),
                  d.foldover_fraction.value_or(NAN), d.temporal_jump.value_or(NAN),
                  d.rms_forward_px, d.fit_ms + d.detail_ms);
    }
  }
  return 0;
}

}  // namespace charanim::cli
