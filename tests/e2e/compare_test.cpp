// `charanim compare` end to end: the sheet and the report for every deformer (mirror, two
// pictures with a true flow, handles), the documented exit codes for bad input, and handles
// mode through `animate` with every --warp.

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/warp/deformer.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;

std::vector<std::string> expected_names() {
  std::vector<std::string> names;
  for (DeformerKind kind : kDeformerKinds) names.emplace_back(to_string(kind));
  names.emplace_back("erbf (no detail)");
  return names;
}

json read_json(const fs::path& p) { return json::parse(test::slurp(p)); }

bool finite_number(const json& j) { return j.is_number() && std::isfinite(j.get<double>()); }

// Every deformer of the report is present, in order, without error, with finite figures.
void expect_every_deformer(const json& report, bool two_pictures, bool truth) {
  const std::vector<std::string> names = expected_names();
  ASSERT_TRUE(report.contains("deformers"));
  ASSERT_EQ(report["deformers"].size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    const json& d = report["deformers"][i];
    SCOPED_TRACE(names[i]);
    EXPECT_EQ(d["name"], names[i]);
    EXPECT_FALSE(d.contains("error")) << d.dump();
    for (const char* key : {"ghosting_mid", "crossdissolve_ghosting_mid", "ratio",
                            "foldover_fraction", "temporal_jump"}) {
      EXPECT_TRUE(finite_number(d[key])) << key << ": " << d.dump();
    }
    EXPECT_TRUE(finite_number(d["rms_px"]["forward"]));
    EXPECT_TRUE(finite_number(d["rms_px"]["backward"]));
    EXPECT_GT(d["timings_ms"]["fit"].get<double>(), 0);
    // Fold prevention runs after every deformer: few of the character's pixels fold over.
    EXPECT_LT(d["foldover_fraction"].get<double>(), 0.01) << d.dump();
    EXPECT_GE(d["temporal_jump"].get<double>(), 1) << "largest over median";
    EXPECT_EQ(d["detail"].get<bool>(), i + 1 < names.size());
    if (two_pictures) {
      ASSERT_TRUE(finite_number(d["reconstruction_l1"])) << d.dump();
      // B is A shifted by a few pixels: A warped by any deformer is close to it.
      EXPECT_LT(d["reconstruction_l1"].get<double>(), 0.1) << d.dump();
    } else {
      EXPECT_TRUE(d["reconstruction_l1"].is_null());
    }
    EXPECT_EQ(finite_number(d["epe_px"]), truth) << d.dump();
  }
}

// The sheet's size as compare_sheet lays it out: up to 4 columns of `cell` px, each cell the
// picture scaled to that width over a 58 px band of three text lines.
cv::Size expected_sheet(cv::Size picture, int deformers, int cell = 320) {
  const int columns = std::min(4, deformers);
  const int rows = (deformers + columns - 1) / columns;
  const int height = static_cast<int>(std::lround(picture.height * double(cell) / picture.width));
  return {columns * cell, rows * (height + 58)};
}

TEST(Compare, MirrorSheetAndReportHaveEveryDeformer) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  ASSERT_TRUE(cv::imwrite((dir / "in.png").string(), c.bgr));
  const auto r = run_cli({"compare", (dir / "in.png").string(), "-o", (dir / "sheet.png").string(),
                          "--report", (dir / "r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const std::string& name : expected_names()) {
    EXPECT_NE(r.out.find(name), std::string::npos) << "summary line for " << name << "\n" << r.out;
  }
  const cv::Mat sheet = cv::imread((dir / "sheet.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(sheet.empty());
  EXPECT_EQ(sheet.type(), CV_8UC3);
  EXPECT_EQ(sheet.size(), expected_sheet(c.bgr.size(), 7));
  // The cells are pictures, not blank: the first one varies.
  cv::Scalar mean, stddev;
  cv::meanStdDev(sheet(cv::Rect(0, 0, 320, 200)), mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 10);
  const json report = read_json(dir / "r.json");
  expect_every_deformer(report, false, false);
  EXPECT_TRUE(report["reference"]["epe_px"].is_null());
  EXPECT_GT(report["anchors"].get<int>(), 0);
  EXPECT_EQ(dir.files(), (std::vector<std::string>{"in.png", "r.json", "sheet.png"}));
}

// B = A moved by (dx, dy); the true flow is that constant shift over A's character.
TEST(Compare, TwoPicturesWithTruthGiveEpeAndReconstructionBesideDis) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const double dx = 5, dy = 3;
  cv::Mat b;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::warpAffine(c.bgr, b, shift, c.bgr.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::Mat truth(c.bgr.size(), CV_16UC3, cv::Scalar::all(0));
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x)
      if (c.mask.at<std::uint8_t>(y, x) >= 128) {
        truth.at<cv::Vec3w>(y, x) = cv::Vec3w(1, static_cast<std::uint16_t>(32768 + 64 * dy),
                                              static_cast<std::uint16_t>(32768 + 64 * dx));
      }
  ASSERT_TRUE(cv::imwrite((dir / "a.png").string(), c.bgr));
  ASSERT_TRUE(cv::imwrite((dir / "b.png").string(), b));
  ASSERT_TRUE(cv::imwrite((dir / "flow.png").string(), truth));
  const auto r = run_cli({"compare", (dir / "a.png").string(), "--second-pose",
                          (dir / "b.png").string(), "--truth", (dir / "flow.png").string(), "-o",
                          (dir / "sheet.png").string(), "--report", (dir / "r.json").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  const json report = read_json(dir / "r.json");
  expect_every_deformer(report, true, true);
  ASSERT_TRUE(finite_number(report["reference"]["epe_px"]));
  ASSERT_TRUE(finite_number(report["reference"]["reconstruction_l1"]));
  // Standing still would cost |(dx, dy)| ≈ 5.8 px: some deformer must do clearly better.
  double best = 1e9;
  for (const json& d : report["deformers"]) best = std::min(best, d["epe_px"].get<double>());
  EXPECT_LT(best, 0.5 * std::hypot(dx, dy)) << report.dump(1);
}

void write_handles(const fs::path& p) {
  // The synthetic 240 × 200 character: the raised arm's tip moves, body and head stay.
  std::ofstream(p) << R"([{"from": [162, 78], "to": [172, 68]},
                          {"from": [120, 130], "to": [120, 130]},
                          {"from": [120, 72], "to": [120, 72]}])";
}

TEST(Compare, HandlesModeRunsEveryDeformer) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  ASSERT_TRUE(cv::imwrite((dir / "in.png").string(), c.bgr));
  write_handles(dir / "h.json");
  const auto r = run_cli({"compare", (dir / "in.png").string(), "--handles", (dir / "h.json").string(),
                          "-o", (dir / "sheet.png").string(), "--report", (dir / "r.json").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_every_deformer(read_json(dir / "r.json"), false, false);
}

// Handles mode works with every deformer.
TEST(Compare, AnimateHandlesWorksWithEveryWarp) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  ASSERT_TRUE(cv::imwrite((dir / "in.png").string(), c.bgr));
  write_handles(dir / "h.json");
  for (DeformerKind kind : kDeformerKinds) {
    const std::string name = to_string(kind);
    SCOPED_TRACE(name);
    const fs::path out = dir / (name + ".gif"), report = dir / (name + ".json");
    const auto r = run_cli({"animate", (dir / "in.png").string(), "--handles", (dir / "h.json").string(),
                            "--warp", name, "-o", out.string(), "--report", report.string(),
                            "--frames", "8", "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_GT(fs::file_size(out), 0u);
    const json j = read_json(report);
    EXPECT_EQ(j["fit"]["method"], name) << j.dump(1);
    EXPECT_EQ(j["quality"]["foldover_fraction"], 0.0) << j.dump(1);
  }
}

TEST(Compare, BadInputsExitWithTheDocumentedCodesAndLeaveNothing) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const std::string in = (dir / "in.png").string(), sheet = (dir / "sheet.png").string();
  ASSERT_TRUE(cv::imwrite(in, c.bgr));
  ASSERT_TRUE(cv::imwrite((dir / "flat.png").string(), cv::Mat(80, 80, CV_8UC3, cv::Scalar(9, 99, 199))));
  ASSERT_TRUE(cv::imwrite((dir / "grey.png").string(), cv::Mat(200, 240, CV_8UC1, cv::Scalar(7))));
  std::ofstream(dir / "junk.png") << "not a picture";
  cv::Mat flipped;
  cv::flip(c.bgr, flipped, 1);
  const std::string other = (dir / "flipped.png").string();
  ASSERT_TRUE(cv::imwrite(other, flipped));
  struct Case {
    std::vector<std::string> args;
    int code;
  };
  const std::vector<Case> cases = {
      {{"compare", in}, 2},                                                   // no -o
      {{"compare", in, "-o", (dir / "sheet.gif").string()}, 2},               // not a PNG sheet
      {{"compare", in, "-o", in}, 2},                                         // sheet = input
      {{"compare", in, "-o", sheet, "--sequence-frames", "1"}, 2},
      {{"compare", in, "-o", sheet, "--truth", (dir / "grey.png").string()}, 2},  // no second pose
      {{"compare", in, "-o", sheet, "--second-pose", in, "--handles", in}, 2},
      {{"compare", (dir / "missing.png").string(), "-o", sheet}, 3},
      {{"compare", (dir / "junk.png").string(), "-o", sheet}, 3},
      {{"compare", in, "-o", (dir / "no" / "sheet.png").string()}, 3},
      {{"compare", in, "-o", sheet, "--second-pose", other, "--truth", (dir / "grey.png").string()}, 3},
      {{"compare", (dir / "flat.png").string(), "-o", sheet}, 4},
  };
  for (const Case& k : cases) {
    std::string line;
    for (const std::string& a : k.args) line += a + " ";
    SCOPED_TRACE(line);
    const auto r = run_cli(k.args);
    EXPECT_EQ(r.exit_code, k.code) << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(sheet));
  }
}

}  // namespace
}  // namespace charanim
