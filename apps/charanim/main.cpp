// charanim: animate the character in a single still picture.
// The CLI only parses arguments into the library's options and calls the pipeline.

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <string>

#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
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
#include "shared_flags.hpp"
#include "studio_command.hpp"

namespace charanim::cli {
namespace {

extern "C" void on_signal(int signal) {
  remove_pending_temporaries();
  ::_exit(128 + signal);
}

// A run touches every page of its buffers for the first time, and on a virtual machine those
// page faults are a large share of the time. Two settings of glibc's allocator (mallopt):
//  - blocks up to 64 MiB (32 MiB where an older glibc refuses more) come from the heap, not from
//    fresh mmap pages, and freed memory goes back to the system only above kHeapReserve +
//    256 MiB of free top, so a buffer freed by one stage is the next stage's without new faults;
//  - the heap's first kHeapReserve bytes are set aside at once (address space, counted as
//    committed memory where overcommit is strict; nothing is touched) and marked for transparent
//    huge pages (madvise MADV_HUGEPAGE, used when the kernel's THP mode is "madvise" or
//    "always"), and every thread allocates from that one heap (M_ARENA_MAX 1): one fault per
//    2 MiB instead of one per 4 KiB.
// Where the kernel has no transparent huge pages the advice is ignored; where the heap cannot
// grow (brk refused), malloc falls back to mmap and nothing is advised.
void tune_allocator() {
#if defined(__GLIBC__)
  constexpr std::size_t kHeapReserve = std::size_t{512} << 20;
  constexpr std::size_t kTrim = kHeapReserve + (std::size_t{256} << 20);
  static_assert(kTrim <= static_cast<std::size_t>(std::numeric_limits<int>::max()));
  // glibc 2.26–2.34 refuse a threshold over 32 MiB on 64-bit systems.
  if (mallopt(M_MMAP_THRESHOLD, 64 << 20) == 0) mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(kTrim));
  mallopt(M_ARENA_MAX, 1);
#if defined(MADV_HUGEPAGE)
  // One small block from the heap with a top pad of kHeapReserve: the heap grows by that much at
  // once (the block is under glibc's smallest mmap threshold, so it comes from the heap).
  mallopt(M_TOP_PAD, static_cast<int>(kHeapReserve));
  const auto start = reinterpret_cast<std::uintptr_t>(sbrk(0));
  void* volatile probe = std::malloc(std::size_t{64} << 10);  // volatile: the pair is not elided
  std::free(probe);
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  mallopt(M_TOP_PAD, 128 << 10);  // glibc's default for later growth
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const std::uintptr_t from = (start + kHuge - 1) & ~(kHuge - 1);
  if (start != static_cast<std::uintptr_t>(-1) && end > from)  // advice: failure is harmless
    madvise(reinterpret_cast<void*>(from), static_cast<std::size_t>(end - from), MADV_HUGEPAGE);
#endif
#endif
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
  StudioCli studio;
  CLI::App* studio_cmd = setup_studio(app, studio);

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
    if (studio_cmd->parsed()) return run_studio(studio);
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
