#pragma once
// Helpers shared by the tests: real pictures from the data folder CHARANIM_SHARED_DATA (tests
// that need it are skipped with a message when it is absent), scratch folders, generated
// pictures and running the built CLI.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "charanim/extract/extract.hpp"

namespace charanim::test {

// The data folder (CHARANIM_SHARED_DATA), or nullopt when it is absent.
std::optional<std::filesystem::path> shared_data();

// Skips the current test with a visible message when the data folder is absent.
#define CHARANIM_REQUIRE_SHARED_DATA(var)                                            \
  const auto var##_opt = ::charanim::test::shared_data();                            \
  if (!var##_opt) GTEST_SKIP() << "../shared/data not found: real-data test skipped"; \
  const std::filesystem::path var = *var##_opt

// The bundled example picture (the cartoon drawn from examples/*.mvg at build time), or nullopt.
std::optional<std::filesystem::path> example_picture();

// The test picture derived from ImageMagick's wizard: at build time (a character on a white
// page), or nullopt.
std::optional<std::filesystem::path> wizard_picture();

// A fresh empty folder under the system's temporary folder, removed at destruction.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  // Names of the files in the folder, sorted.
  std::vector<std::string> files() const;

 private:
  std::filesystem::path path_;
};

struct CliResult {
  int exit_code = -1;      // the exit status, or 128 + the signal that ended the run
  std::string out;
  std::string err;
  double seconds = 0;      // wall-clock time of the run
  bool timed_out = false;  // killed after CliOptions::timeout_s
};

struct CliOptions {
  std::vector<std::string> env;       // "NAME=value" entries replacing or adding to the inherited ones
  double timeout_s = 0;               // > 0: SIGKILL the run after this many seconds
  long long file_size_limit = -1;     // ≥ 0: RLIMIT_FSIZE in bytes, SIGXFSZ ignored (a full disk)
};

// Runs the built charanim executable with `args` (no shell), capturing stdout and stderr.
CliResult run_cli(const std::vector<std::string>& args);
CliResult run_cli(const std::vector<std::string>& args, const CliOptions& options);

// A run of the CLI in the background, for tests that signal it while it works.
class CliProcess {
 public:
  CliProcess(const std::vector<std::string>& args, const CliOptions& options = {});
  ~CliProcess();  // kills and reaps a run that was not waited for
  CliProcess(const CliProcess&) = delete;
  CliProcess& operator=(const CliProcess&) = delete;
  bool running();                // false once it has ended (then wait() returns at once)
  void send_signal(int signal);  // e.g. SIGINT, SIGTERM
  CliResult wait();              // waits (up to the timeout), then collects the result

 private:
  ScratchDir capture_;
  CliOptions options_;
  int pid_ = -1;
  int status_ = 0;
  bool reaped_ = false;
  double started_ = 0;
};

// A synthetic character: a two-tone figure (body, head, one arm raised) on a textured
// background, with its exact mask. Deterministic.
struct SyntheticCharacter {
  cv::Mat bgr;
  cv::Mat mask;
};
SyntheticCharacter make_synthetic_character(cv::Size size = {240, 200});

// The whole content of a file ("" when it cannot be read).
// A matte whose alpha is `alpha` (CV_8UC1), its box the bounding box of alpha ≥ 128.
Matte matte_of(const cv::Mat& alpha);

std::string slurp(const std::filesystem::path& path);

// Number of lines in a text (a final line without a newline counts).
int count_lines(const std::string& text);

}  // namespace charanim::test
