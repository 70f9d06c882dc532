#pragma once
// Helpers shared by the tests: real data from ../shared/data (skipped with a message when
// absent), scratch folders, generated pictures and running the built CLI.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace charanim::test {

// ../shared/data, or nullopt when it is not beside the project.
std::optional<std::filesystem::path> shared_data();

// Skips the current test with a visible message when ../shared/data is absent.
#define CHARANIM_REQUIRE_SHARED_DATA(var)                                            \
  const auto var##_opt = ::charanim::test::shared_data();                            \
  if (!var##_opt) GTEST_SKIP() << "../shared/data not found: real-data test skipped"; \
  const std::filesystem::path var = *var##_opt

// The bundled example picture (derived from ImageMagick's wizard: at build time), or nullopt.
std::optional<std::filesystem::path> example_picture();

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
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs the built charanim executable with `args` (no shell), capturing stdout and stderr.
CliResult run_cli(const std::vector<std::string>& args);

// A synthetic character: a two-tone figure (body, head, one arm raised) on a textured
// background, with its exact mask. Deterministic.
struct SyntheticCharacter {
  cv::Mat bgr;
  cv::Mat mask;
};
SyntheticCharacter make_synthetic_character(cv::Size size = {240, 200});

// The whole content of a file ("" when it cannot be read).
std::string slurp(const std::filesystem::path& path);

// Number of lines in a text (a final line without a newline counts).
int count_lines(const std::string& text);

}  // namespace charanim::test
