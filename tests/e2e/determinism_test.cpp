// Determinism: the same input and options give the same bytes, run after
// run and whatever the number of threads. OpenCV's parallel loops are the only threads of a run;
// OpenCV reads its thread count from OPENCV_FOR_THREADS_NUM (1 = every loop serial). The name
// OPENCV_NUM_THREADS, which OpenCV does not read, is set alike so that a reader of either finds it.

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "support/test_support.hpp"

namespace charanim {
namespace {
namespace fs = std::filesystem;
using test::CliOptions;
using test::run_cli;

CliOptions threads(int n) {
  CliOptions o;
  o.env = {"OPENCV_FOR_THREADS_NUM=" + std::to_string(n), "OPENCV_NUM_THREADS=" + std::to_string(n)};
  return o;
}

// Every output file of a run (a container, or numbered PNG frames) concatenated by name.
std::string output_bytes(const test::ScratchDir& folder) {
  std::string all;
  for (const std::string& name : folder.files()) all += name + ":" + test::slurp(folder / name) + "\n";
  return all;
}

// Runs `picture` three times per format (1 thread, 2 threads, 2 threads again) and expects the
// same bytes from each.
void expect_same_bytes(const fs::path& picture, const std::vector<std::string>& formats) {
  for (const std::string& format : formats) {
    std::string first;
    int run = 0;
    for (const int n : {1, 2, 2}) {
      test::ScratchDir out;
      const auto r = run_cli({"animate", picture.string(), "-o", (out / ("o." + format)).string(),
                              "--frames", "6", "-q"},
                             threads(n));
      ASSERT_EQ(r.exit_code, 0) << picture << " " << format << ": " << r.err;
      const std::string bytes = output_bytes(out);
      ASSERT_GT(bytes.size(), 100u);
      if (run++ == 0) {
        first = bytes;
      } else {
        EXPECT_TRUE(bytes == first) << picture << " ." << format << " with " << n
                                    << " threads differs from the first run (1 thread)";
      }
    }
  }
}

TEST(Determinism, SyntheticPictureSameBytesAcrossRunsAndThreadCounts) {
  test::ScratchDir dir;
  const fs::path in = dir / "character.png";
  ASSERT_TRUE(cv::imwrite(in.string(), test::make_synthetic_character({200, 160}).bgr));
  expect_same_bytes(in, {"gif", "png", "webp"});
}

TEST(Determinism, RealPictureSameBytesAcrossRunsAndThreadCounts) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  expect_same_bytes(data / "portraits" / "mls_toy.jpg", {"gif", "png"});
  expect_same_bytes(data / "alpha" / "wesnoth_humans_fencer.png", {"gif", "png"});
}

}  // namespace
}  // namespace charanim
