#include "extract_command.hpp"

#include <chrono>
#include <iostream>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/extract/overlay.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/core/options.hpp"
#include "charanim/pipeline/config.hpp"
#include "charanim/pipeline/extract_report.hpp"
#include "charanim/pipeline/face_reader.hpp"
#include "shared_flags.hpp"

namespace charanim::cli {

CLI::App* setup_extract(CLI::App& app, ExtractCli& cli) {
  CLI::App* cmd = app.add_subcommand(
      "extract", "Find the character of INPUT and write its matte (8-bit alpha, white = character).");
  cmd->footer(
      "Examples:\n"
      "  charanim extract photo.jpg -o matte.png --overlay overlay.png\n"
      "  charanim extract photo.jpg -o matte.png --rect 40,20,200,300 --report extract.json\n"
      "  charanim extract photo.jpg -o matte.png --config run.json   # its \"extract\" options");
  cmd->add_option("--config", cli.config,
                  "Read the extraction options (the \"extract\" and \"face\" sections) from this JSON file, as "
                  "written by 'animate --save-config'; the file's other sections are checked and "
                  "not used")
      ->check(CLI::ExistingFile)
      ->each([&cli](const std::string& path) {
        try {
          AnimateOptions all;
          all.extract = cli.options;
          all.face = cli.face;
          load_config_file(path, all);
          if (std::optional<std::string> problem =
                  first_problem({all.extract.validate(), all.face.validate()})) {
            throw Error(ErrorCode::usage, "'" + path + "': " + *problem);
          }
          cli.options = all.extract;
          cli.face = all.face;
        } catch (const Error& e) {
          throw CLI::ValidationError(e.what());  // exit 2 with one line; CLI11 adds "--config: "
        }
      })
      ->group("Input and output");
  cmd->add_option("INPUT", cli.input, "Picture with a character (PNG, JPEG, WebP, TIFF, BMP, GIF, HEIC, AVIF)")
      ->required()
      ->group("Input and output");
  cmd->add_option("-o,--output", cli.output, "Matte to write (PNG, 8-bit grey)")
      ->required()
      ->group("Input and output");
  cmd->add_option("--overlay", cli.overlay,
                  "Also write a picture of the regions, the box and the matte outline over INPUT")
      ->group("Input and output");
  cmd->add_option("--report", cli.report, "Write a JSON report (box, regions, timings) to this file")
      ->group("Input and output");
  add_extraction_hint_flags(cmd, cli.rect, cli.mask, "Hints");
  add_face_model_flag(cmd, cli.face.model_path, "Hints");
  add_max_pixels_flag(cmd, cli.read, "Input and output");
  cmd->add_flag("-q,--quiet", cli.quiet, "Print nothing on success")->group("Input and output");
  return cmd;
}

cv::Mat read_hint_mask(const std::string& path, const ReadOptions& read) {
  const Image m = read_image(path, read);
  cv::Mat grey;
  cv::cvtColor(m.bgr, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

int run_extract(ExtractCli& cli) {
  ensure_not_same_file(cli.input, cli.output);
  if (!cli.overlay.empty()) {
    ensure_not_same_file(cli.input, cli.overlay);
    ensure_not_same_file(cli.output, cli.overlay);
  }
  if (!cli.report.empty()) {
    ensure_not_same_file(cli.input, cli.report);
    ensure_not_same_file(cli.output, cli.report);
  }
  if (!cli.rect.empty()) cli.options.hint_rect = parse_rect(cli.rect);
  // Every output goes to a temporary file first (a missing folder is said before the work) and
  // all are renamed into place together at the end: a failure leaves none of them.
  AtomicFile matte_file(cli.output);
  std::optional<AtomicFile> overlay_file, report_file;
  if (!cli.overlay.empty()) overlay_file.emplace(cli.overlay);
  if (!cli.report.empty()) report_file.emplace(cli.report);
  const auto t0 = std::chrono::steady_clock::now();
  const Image image = read_image(cli.input, cli.read);
  FaceReader faces(cli.face);  // a face found in the picture guides the extraction
  if (!image.has_alpha() || is_constant(image.alpha, 255)) faces.start();
  if (!cli.mask.empty()) cli.options.hint_mask = read_hint_mask(cli.mask, cli.read);
  const double read_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const Matte matte = [&] {
    try {
      return extract_character(image, cli.options, faces.boxes_of(image.bgr));
    } catch (const Error& e) {
      throw Error(e.code(), cli.input + ": " + e.what());  // name the file in the one line
    }
  }();
  write_png(matte_file, matte.alpha);
  if (overlay_file) write_png(*overlay_file, extraction_overlay(image, matte));
  if (report_file) report_file->write(extract_report_json(cli.input, image, matte, faces, read_ms));
  matte_file.commit();
  if (overlay_file) overlay_file->commit();
  if (report_file) report_file->commit();
  if (!cli.quiet && !faces.problem().empty())
    std::cerr << "charanim: warning: " << cli.input << ": no face model (" << faces.problem()
              << "): the extraction goes without a face\n";
  if (!cli.quiet) {
    const ExtractSummary& s = matte.summary;
    std::cout << cli.output << ": " << matte.source << ", box " << matte.box.x << "," << matte.box.y
              << "," << matte.box.width << "," << matte.box.height << ", " << s.character_regions
              << " of " << s.regions << " regions, " << static_cast<int>(s.total_ms + 0.5) << " ms\n";
  }
  return 0;
}

}  // namespace charanim::cli
