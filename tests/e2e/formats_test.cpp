// Every output format end to end through the CLI, decoded with the format's own library; the
// transparent background; --save-config / --config replay; batch mode with a broken input.
// Small pictures and few frames keep it fast.

#include <algorithm>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "support/test_support.hpp"
#include "unit/io/decode_test_support.hpp"
#include "unit/io/gif_test_support.hpp"

namespace charanim {
namespace {
namespace fs = std::filesystem;
using test::run_cli;

using test::slurp;

std::vector<std::string> list_dir(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The wizard test picture at 72 × 96 (a character on a white page), written into `dir`.
std::optional<fs::path> small_wizard(const test::ScratchDir& dir, const std::string& name = "w.png") {
  const auto example = test::wizard_picture();
  if (!example) return std::nullopt;
  const cv::Mat full = cv::imread(example->string());
  cv::Mat small;
  cv::resize(full, small, {72, 96}, 0, 0, cv::INTER_AREA);
  const fs::path p = dir / name;
  cv::imwrite(p.string(), small);
  return p;
}

#define REQUIRE_WIZARD(var, dir)                                                    \
  const auto var##_opt = small_wizard(dir);                                         \
  if (!var##_opt) GTEST_SKIP() << "wizard picture not built (ImageMagick missing)"; \
  const fs::path var = *var##_opt

// Pixel (x, y) of the picture is character (alpha 255 in the extraction) or page (alpha 0):
// taken from charanim's own matte so the checks follow the extraction, not a guess.
struct Probe {
  cv::Point inside, outside;
};

Probe probe_points(const fs::path& input, const test::ScratchDir& dir) {
  const auto r = run_cli({"animate", input.string(), "-o", (dir / "probe.png").string(),
                          "--frames", "2", "--background", "transparent", "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat a = cv::imread((dir / "probe-000.png").string(), cv::IMREAD_UNCHANGED);
  Probe p{{-1, -1}, {-1, -1}};
  if (a.empty() || a.channels() != 4) return p;
  cv::Mat alpha;
  cv::extractChannel(a, alpha, 3);
  cv::Mat core, clear;
  cv::erode(alpha == 255, core, cv::Mat(), {-1, -1}, 3);
  cv::erode(alpha == 0, clear, cv::Mat(), {-1, -1}, 3);
  std::vector<cv::Point> in, out;
  cv::findNonZero(core, in);
  cv::findNonZero(clear, out);
  if (!in.empty()) p.inside = in[in.size() / 2];
  if (!out.empty()) p.outside = out.front();
  return p;
}

TEST(Formats, GifDecodesWithFramesSizeRateAndLoop) {
  test::ScratchDir dir;
  REQUIRE_WIZARD(in, dir);
  const auto r = run_cli({"animate", in.string(), "-o", (dir / "a.gif").string(), "--frames", "6",
                          "--fps", "10", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const test::DecodedGif gif = test::decode_gif(dir / "a.gif");
  ASSERT_TRUE(gif.ok);
  EXPECT_EQ(gif.frames, 6);
  EXPECT_EQ(gif.width, 72);
  EXPECT_EQ(gif.height, 96);
  EXPECT_EQ(gif.loop_count, 0);
  for (int d : gif.delays_cs) EXPECT_EQ(d, 10);

  const auto once = run_cli({"animate", in.string(), "-o", (dir / "o.gif").string(), "--frames",
                             "4", "--loop", "once", "-q"});
  ASSERT_EQ(once.exit_code, 0) << once.err;
  EXPECT_EQ(test::decode_gif(dir / "o.gif").loop_count, -1) << "--loop once: plays once";
}

TEST(Formats, WebpDecodesAndTransparentBackgroundHasAlpha) {
  test::ScratchDir dir;
  REQUIRE_WIZARD(in, dir);
  const Probe probe = probe_points(in, dir);
  ASSERT_GE(probe.inside.x, 0);
  ASSERT_GE(probe.outside.x, 0);
  const auto r = run_cli({"animate", in.string(), "-o", (dir / "a.webp").string(), "--frames",
                          "6", "--fps", "8", "--background", "transparent", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const test::DecodedWebp webp = test::decode_webp(dir / "a.webp");
  ASSERT_TRUE(webp.ok);
  EXPECT_EQ(webp.frames, 6);
  EXPECT_EQ(webp.width, 72);
  EXPECT_EQ(webp.height, 96);
  EXPECT_EQ(webp.loop_count, 0);
  EXPECT_TRUE(webp.has_alpha);
  EXPECT_EQ(webp.timestamps_ms.back(), 750) << "6 frames at 8 fps";
  EXPECT_EQ(webp.bgra[0].at<cv::Vec4b>(probe.outside)[3], 0) << "outside the character";
  EXPECT_EQ(webp.bgra[0].at<cv::Vec4b>(probe.inside)[3], 255) << "inside the character";

  const auto opaque = run_cli({"animate", in.string(), "-o", (dir / "b.webp").string(),
                               "--frames", "4", "--quality", "80", "-q"});
  ASSERT_EQ(opaque.exit_code, 0) << opaque.err;
  const test::DecodedWebp b = test::decode_webp(dir / "b.webp");
  EXPECT_EQ(b.frames, 4);
  EXPECT_FALSE(b.has_alpha);
}

TEST(Formats, PngFramesWithTransparentBackgroundAndSpriteSheet) {
  test::ScratchDir dir;
  REQUIRE_WIZARD(in, dir);
  const Probe probe = probe_points(in, dir);
  ASSERT_GE(probe.inside.x, 0);
  fs::create_directory(dir / "out");
  const auto r = run_cli({"animate", in.string(), "-o", (dir / "out" / "f.png").string(),
                          "--frames", "5", "--background", "transparent", "--sprite-sheet",
                          (dir / "out" / "sheet.png").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto files = list_dir(dir / "out");
  EXPECT_EQ(files, (std::vector<std::string>{"f-000.png", "f-001.png", "f-002.png", "f-003.png",
                                             "f-004.png", "sheet.json", "sheet.png"}));
  const cv::Mat f0 = cv::imread((dir / "out" / "f-000.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(f0.type(), CV_8UC4);
  EXPECT_EQ(f0.size(), cv::Size(72, 96));
  EXPECT_EQ(f0.at<cv::Vec4b>(probe.outside)[3], 0);
  EXPECT_EQ(f0.at<cv::Vec4b>(probe.inside)[3], 255);
  const cv::Mat sheet = cv::imread((dir / "out" / "sheet.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(sheet.size(), cv::Size(3 * 72, 2 * 96));
  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "out" / "sheet.json"));
  ASSERT_EQ(j["frames"].size(), 5u);
  EXPECT_EQ(j["frames"][4]["x"], 72);
  EXPECT_EQ(j["frames"][4]["y"], 96);
  EXPECT_EQ(cv::norm(sheet(cv::Rect(72, 96, 72, 96)),
                     cv::imread((dir / "out" / "f-004.png").string(), cv::IMREAD_UNCHANGED),
                     cv::NORM_INF),
            0);
}

TEST(Formats, Mp4DecodesAsH264WithFramesRateAndEvenSize) {
  test::ScratchDir dir;
  const auto example = test::wizard_picture();
  if (!example) GTEST_SKIP() << "wizard picture not built";
  cv::Mat small;
  cv::resize(cv::imread(example->string()), small, {71, 95}, 0, 0, cv::INTER_AREA);  // odd
  cv::imwrite((dir / "odd.png").string(), small);
  const auto r = run_cli({"animate", (dir / "odd.png").string(), "-o", (dir / "a.mp4").string(),
                          "--frames", "8", "--duration", "0.5", "--easing", "smooth", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const test::DecodedVideo v = test::decode_video(dir / "a.mp4");
  ASSERT_TRUE(v.ok);
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.pixel_format, "yuv420p");
  EXPECT_EQ(v.width, 72);
  EXPECT_EQ(v.height, 96);
  EXPECT_NEAR(v.fps, 16.0, 1e-6) << "8 frames in 0.5 s";
  EXPECT_EQ(v.bgr.size(), 8u);

  const auto alpha = run_cli({"animate", (dir / "odd.png").string(), "-o",
                              (dir / "t.mp4").string(), "--background", "transparent", "-q"});
  EXPECT_EQ(alpha.exit_code, 2) << "MP4 has no alpha";
  EXPECT_EQ(test::count_lines(alpha.err), 1) << alpha.err;
  EXPECT_FALSE(fs::exists(dir / "t.mp4"));
}

TEST(Formats, NullRendersAndWritesOnlyTheReport) {
  test::ScratchDir dir;
  REQUIRE_WIZARD(in, dir);
  const auto r = run_cli({"animate", in.string(), "--format", "null", "--frames", "4", "--report",
                          (dir / "r.json").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(dir.files(), (std::vector<std::string>{"r.json", "w.png"}));
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "r.json"));
  EXPECT_EQ(report["frames"], 4);
  EXPECT_EQ(report["output"]["format"], "null");
  EXPECT_EQ(report["output"]["bytes"], 0);
}

TEST(Config, SaveThenReplayGivesByteIdenticalOutput) {
  test::ScratchDir dir;
  REQUIRE_WIZARD(in, dir);
  const auto a = run_cli({"animate", in.string(), "-o", (dir / "a.gif").string(), "--frames", "5",
                          "--hold", "1", "--seed", "7", "--easing", "smooth", "--save-config",
                          (dir / "c.json").string(), "-q"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const nlohmann::json c = nlohmann::json::parse(slurp(dir / "c.json"));
  EXPECT_EQ(c["seed"], 7);
  EXPECT_EQ(c["schedule"]["hold"], 1);
  const auto b = run_cli({"animate", in.string(), "-o", (dir / "b.gif").string(), "--config",
                          (dir / "c.json").string(), "-q"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(slurp(dir / "a.gif"), slurp(dir / "b.gif"));

  // A flag on the command line overrides the file.
  const auto d = run_cli({"animate", in.string(), "-o", (dir / "d.gif").string(), "--config",
                          (dir / "c.json").string(), "--frames", "4", "-q"});
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(test::decode_gif(dir / "d.gif").frames, 4);

  std::ofstream(dir / "bad.json") << R"({"schedule": {"framez": 3}})";
  const auto bad = run_cli({"animate", in.string(), "-o", (dir / "e.gif").string(), "--config",
                            (dir / "bad.json").string(), "-q"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(test::count_lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("schedule.framez"), std::string::npos) << bad.err;
}

TEST(Batch, OneBrokenInputIsReportedAndTheOthersAreDone) {
  test::ScratchDir dir;
  REQUIRE_WIZARD(first, dir);
  std::vector<std::string> args = {"animate"};
  const cv::Mat w = cv::imread(first.string());
  for (int i = 0; i < 9; ++i) {
    cv::Mat shifted;
    cv::flip(w, shifted, i % 2 ? 1 : -1);  // a little variety; any picture with a character
    const fs::path p = dir / ("in" + std::to_string(i) + ".png");
    cv::imwrite(p.string(), i == 0 ? w : shifted);
    args.push_back(p.string());
  }
  std::ofstream(dir / "broken.png") << "not a picture";
  args.insert(args.begin() + 5, (dir / "broken.png").string());
  for (const std::string& s : std::vector<std::string>{"-o", (dir / "out/").string(), "--frames", "3", "-j", "2", "-q",
                               "--report", (dir / "batch.json").string()}) {
    args.push_back(s);
  }
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, 3) << "the broken input's exit code";
  EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("broken.png"), std::string::npos) << r.err;
  const auto outputs = list_dir(dir / "out");
  EXPECT_EQ(outputs.size(), 9u);
  for (int i = 0; i < 9; ++i) {
    const std::string name = "in" + std::to_string(i) + ".gif";
    EXPECT_NE(std::find(outputs.begin(), outputs.end(), name), outputs.end()) << name;
  }
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "batch.json"));
  ASSERT_EQ(report.size(), 10u);
  EXPECT_EQ(report[4]["exit_code"], 3);
  EXPECT_EQ(report[0]["frames"], 3);
}

TEST(Help, GroupedByStageWithDefaultsAndExamples) {
  const auto r = run_cli({"animate", "--help"});
  ASSERT_EQ(r.exit_code, 0);
  for (const char* s : {"Input and output", "Key poses", "Fit", "Render", "Animation schedule",
                        "Encode", "Configuration and batch", "Examples", "--loop", "--easing",
                        "--hold", "--duration", "--background", "--quality", "--sprite-sheet",
                        "--config", "--save-config", "--jobs", "=pingpong", "=inpaint"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
  }
}

}  // namespace
}  // namespace charanim
