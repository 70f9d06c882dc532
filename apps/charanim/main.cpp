// charanim: animate the character in a single still picture.
// The CLI only parses arguments into the library's options and calls the pipeline.

#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>

#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "charanim/core/error.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/version.hpp"
#include "animate_command.hpp"
#include "compare_command.hpp"
#include "extract_command.hpp"
#include "inspect_command.hpp"

namespace charanim::cli {
namespace {

extern "C" void on_signal(int signal) {
  remove_pending_temporaries();
  ::_exit(128 + signal);
}

// glibc serves blocks over 128 KiB with fresh mmap pages until its adaptive threshold has
// grown, and gives freed memory back at once: a one-picture run pays a page fault for every
// page of every picture-sized buffer. Keeping up to 64 MiB blocks on the heap and returning
// memory only above 256 MiB of free top makes `extract` 10–25% faster (median of 7 runs on
// ../shared/data/masks: grabcut_person7 361 → 305 ms, alphamatting_GT04 481 → 438 ms,
// grabcut_106024 839 → 624 ms) for a peak resident size 4% higher (`animate` of the bundled
// wizard 113 → 118 MB, of portraits/painting_mona-lisa 235 → 243 MB).
void tune_allocator() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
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
  tune_allocator();
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  CLI::App app("charanim " + std::string(kVersion) +
               ": animate the character in a single still picture (no rigging, no model, no GPU)",
               "charanim");
  app.set_version_flag("--version", std::string(kVersion));
  app.require_subcommand(1);
  app.footer("Run 'charanim SUBCOMMAND --help' for a subcommand's options.\n"
             "Exit codes: 0 ok, 1 internal error, 2 usage, 3 unreadable or invalid input, "
             "4 no character found.");
  // Each subcommand: a setup_x that registers its flags and a run_x that calls the library.
  AnimateCli animate;
  CLI::App* animate_cmd = setup_animate(app, animate);
  ExtractCli extract;
  CLI::App* extract_cmd = setup_extract(app, extract);
  InspectCli inspect;
  CLI::App* inspect_cmd = setup_inspect(app, inspect);
  CompareCli compare;
  CLI::App* compare_cmd = setup_compare(app, compare);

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
    if (animate_cmd->parsed()) return run_animate(animate);
    if (extract_cmd->parsed()) return run_extract(extract);
    if (inspect_cmd->parsed()) return run_inspect(inspect);
    if (compare_cmd->parsed()) return run_compare(compare);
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
