// The command-line contract: exit codes, one-line errors, no partial output, determinism, and
// one end-to-end run of the bundled example.

#include <algorithm>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "support/test_support.hpp"
#include "unit/io/gif_test_support.hpp"

namespace charanim {
namespace {
namespace fs = std::filesystem;
using test::run_cli;

using test::slurp;

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

TEST(Cli, HelpListsEveryOptionWithItsDefault) {
  const auto top = run_cli({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("animate"), std::string::npos);
  EXPECT_NE(top.out.find("Exit codes"), std::string::npos);
  const auto sub = run_cli({"animate", "--help"});
  EXPECT_EQ(sub.exit_code, 0);
  for (const char* s : {"--output", "--frames", "--fps", "--kernels", "--seed", "--max-pixels",
                        "--report", "--format", "--quiet"}) {
    EXPECT_NE(sub.out.find(s), std::string::npos) << s;
  }
  EXPECT_NE(sub.out.find("=24"), std::string::npos) << "frames default shown";
  EXPECT_NE(sub.out.find("=12"), std::string::npos) << "fps default shown";
}

TEST(Cli, SharedFlagsAreCheckedAlikeInEverySubcommand) {
  // --seed, --max-pixels and --part are declared once: inspect refuses what animate refuses.
  for (const char* sub : {"animate", "inspect"}) {
    SCOPED_TRACE(sub);
    const auto seed = run_cli({sub, "in.png", "-o", "out", "--seed", "-1"});
    EXPECT_EQ(seed.exit_code, 2);
    EXPECT_NE(seed.err.find("--seed must be a whole number"), std::string::npos) << seed.err;
    const auto pixels = run_cli({sub, "in.png", "-o", "out", "--max-pixels", "0"});
    EXPECT_EQ(pixels.exit_code, 2) << pixels.err;
    const auto help = run_cli({sub, "--help"});
    EXPECT_NE(help.out.find("UINT64"), std::string::npos) << help.out;
    EXPECT_NE(help.out.find("(checked before decoding)"), std::string::npos) << help.out;
  }
}

TEST(Inspect, MakesAMissingOutputFolderAndWritesEveryPicture) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  ASSERT_TRUE(cv::imwrite((dir / "in.png").string(), c.bgr));
  const fs::path look = dir / "look" / "deeper";
  ASSERT_FALSE(fs::exists(look));
  const auto r = run_cli({"inspect", (dir / "in.png").string(), "-o", look.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  ASSERT_TRUE(fs::is_directory(look));
  for (const char* name : {"1-matte.png", "2-regions.png", "3-blocks.png", "4-matches.png",
                           "5-anchors.png", "6-poses.png"}) {
    const cv::Mat img = cv::imread((look / name).string());
    EXPECT_FALSE(img.empty()) << name;
  }
  // A file where the folder should be: exit 3, one line naming it.
  write_text(dir / "file", "x");
  const auto clash =
      run_cli({"inspect", (dir / "in.png").string(), "-o", (dir / "file").string(), "-q"});
  EXPECT_EQ(clash.exit_code, 3) << clash.err;
  EXPECT_NE(clash.err.find((dir / "file").string()), std::string::npos) << clash.err;
  EXPECT_EQ(std::count(clash.err.begin(), clash.err.end(), '\n'), 1) << clash.err;
}

TEST(Cli, WithoutTheFaceModelTheCascadesLookAndTheReportSaysSo) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  ASSERT_TRUE(cv::imwrite((dir / "in.png").string(), c.bgr));
  const std::string missing = (dir / "no-such-model.dat").string();
  const std::vector<std::string> args = {"animate",      (dir / "in.png").string(),
                                         "-o",           (dir / "a.gif").string(),
                                         "--frames",     "4",
                                         "--face-model", missing,
                                         "--report",     (dir / "a.json").string()};
  const auto r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "a.json"));
  const std::string detector = report["part"]["detector"];
  EXPECT_TRUE(detector == "cascade" || detector == "silhouette" || detector == "none") << detector;
  EXPECT_NE(report["part"]["reason"].get<std::string>().find("no face model"), std::string::npos)
      << report["part"]["reason"];
  EXPECT_TRUE(report["face"].is_null());
  EXPECT_EQ(report["warnings"].size(), 1u);
  std::vector<std::string> quiet = args;
  quiet.push_back("-q");
  const auto q = run_cli(quiet);
  ASSERT_EQ(q.exit_code, 0) << q.err;
  EXPECT_TRUE(q.err.empty()) << q.err;
}

TEST(Cli, UnknownOptionAndBadValueExit2WithOneLine) {
  test::ScratchDir dir;
  const auto unknown = run_cli({"animate", "in.png", "-o", (dir / "o.gif").string(), "--bogus"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(test::count_lines(unknown.err), 1) << unknown.err;
  const auto bad = run_cli({"animate", "in.png", "-o", (dir / "o.gif").string(), "--frames", "0"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(test::count_lines(bad.err), 1) << bad.err;
  const auto nan = run_cli({"animate", "in.png", "-o", (dir / "o.gif").string(), "--fps", "nan"});
  EXPECT_EQ(nan.exit_code, 2);
  EXPECT_EQ(test::count_lines(nan.err), 1) << nan.err;
  const auto none = run_cli({});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_TRUE(dir.files().empty());
}

struct BadInput {
  std::string name;
  std::string bytes;
};

TEST(Cli, BadInputsExit3NamingTheFileAndLeaveNoOutput) {
  test::ScratchDir dir;
  cv::Mat m(64, 64, CV_8UC3);
  cv::randu(m, 0, 255);
  std::vector<std::uint8_t> png;
  cv::imencode(".png", m, png);
  const std::string truncated(png.begin(), png.begin() + static_cast<long>(png.size() / 2));
  std::string bomb = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                      0, 1, (char)0x86, (char)0xA0, 0, 1, (char)0x86, (char)0xA0, 8, 6, 0, 0, 0, 0, 0, 0, 0};
  const std::vector<BadInput> inputs = {
      {"empty.png", ""}, {"text.png", "hello, not a picture\n"}, {"truncated.png", truncated},
      {"bomb.png", bomb}};
  for (const BadInput& in : inputs) write_text(dir / in.name, in.bytes);
  fs::create_directory(dir / "out");
  for (const std::string name : {"missing.png", "empty.png", "text.png", "truncated.png", "bomb.png"}) {
    const fs::path input = dir / name;
    const auto r = run_cli({"animate", input.string(), "-o", (dir / "out" / "o.gif").string(), "-q"});
    EXPECT_EQ(r.exit_code, 3) << name << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find(input.string()), std::string::npos) << name << ": " << r.err;
    EXPECT_TRUE(fs::is_empty(dir / "out")) << name;
  }
}

TEST(Cli, OutputEqualToInputExits2AndKeepsTheInput) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const fs::path in = dir / "in.png";
  ASSERT_TRUE(cv::imwrite(in.string(), c.bgr));
  const std::string before = slurp(in);
  const auto r = run_cli({"animate", in.string(), "-o", in.string(), "-q"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
  EXPECT_EQ(slurp(in), before);
}

TEST(Cli, UniformPictureExits4) {
  test::ScratchDir dir;
  ASSERT_TRUE(cv::imwrite((dir / "flat.png").string(), cv::Mat(80, 80, CV_8UC3, cv::Scalar(9, 99, 199))));
  const auto r = run_cli({"animate", (dir / "flat.png").string(), "-o", (dir / "o.gif").string(), "-q"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o.gif"));
}

TEST(Cli, MissingOutputFolderExits3) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  ASSERT_TRUE(cv::imwrite((dir / "in.png").string(), c.bgr));
  const auto r = run_cli({"animate", (dir / "in.png").string(), "-o", (dir / "no" / "o.gif").string(), "-q"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
}

TEST(Cli, ExtractReadsTheExtractSectionOfAConfig) {
  test::ScratchDir dir;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const std::string in = (dir / "in.png").string();
  ASSERT_TRUE(cv::imwrite(in, c.bgr));
  // A config saved by animate, with the box choice turned off in its extract section.
  const auto saved = run_cli({"animate", in, "-o", (dir / "a.png").string(), "--frames", "2",
                              "--save-config", (dir / "all.json").string(), "-q"});
  ASSERT_EQ(saved.exit_code, 0) << saved.err;
  nlohmann::json config = nlohmann::json::parse(slurp(dir / "all.json"));
  ASSERT_TRUE(config["extract"]["choose_box"].get<bool>());
  write_text(dir / "defaults.json", config.dump());
  config["extract"]["choose_box"] = false;
  write_text(dir / "no_choice.json", config.dump());

  auto extract = [&](const std::string& name, const std::string& cfg) {
    std::vector<std::string> args = {"extract", in, "-o", (dir / (name + ".png")).string(),
                                     "--report", (dir / (name + ".json")).string(), "-q"};
    if (!cfg.empty()) args.insert(args.end(), {"--config", (dir / cfg).string()});
    return run_cli(args);
  };
  ASSERT_EQ(extract("plain", "").exit_code, 0);
  ASSERT_EQ(extract("defaults", "defaults.json").exit_code, 0);
  ASSERT_EQ(extract("no_choice", "no_choice.json").exit_code, 0);
  EXPECT_EQ(slurp(dir / "plain.png"), slurp(dir / "defaults.png")) << "the saved defaults change nothing";
  // Four boxes of the frame and the regions, and two edge-box proposals.
  const nlohmann::json plain = nlohmann::json::parse(slurp(dir / "plain.json"));
  EXPECT_EQ(plain["box_candidates"], 6);
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "no_choice.json"))["box_candidates"], 0);
  // Each box tried is listed with its kind and score; the winner's kind is box_from, and no
  // candidate of a finite score beats the winner's (a proposal's counts less by its margin).
  ASSERT_EQ(plain["candidates"].size(), 6u);
  EXPECT_EQ(plain["candidates"][0]["kind"], "centred");
  EXPECT_EQ(plain["candidates"][5]["kind"], "edge-box");
  const double margin = 0.015;  // a proposal's margin in the box choice (kProposalMargin, extract.cpp)
  auto ranked = [&](const nlohmann::json& c) {
    return c["score"].get<double>() - (c["kind"] == "edge-box" ? margin : 0.0);
  };
  double best = -1e9;
  std::string best_kind;
  for (const auto& c : plain["candidates"]) {
    ASSERT_EQ(c["box"].size(), 4u);
    if (!c["score"].is_null() && ranked(c) > best) {
      best = ranked(c);
      best_kind = c["kind"].get<std::string>();
    }
  }
  EXPECT_EQ(plain["box_from"], best_kind);

  config["extract"]["working_size"] = 5;  // out of range: one line naming the file, exit 2
  write_text(dir / "bad.json", config.dump());
  const auto bad = extract("bad", "bad.json");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(test::count_lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("bad.json"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad.png"));
}

TEST(Example, AnimatesToALoopingGifTwiceByteIdentical) {
  const auto example = test::example_picture();
  if (!example) GTEST_SKIP() << "example picture not built (ImageMagick's convert missing)";
  test::ScratchDir dir;
  const auto r1 = run_cli({"animate", example->string(), "-o", (dir / "a.gif").string(), "--report",
                           (dir / "a.json").string(), "-q"});
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  EXPECT_TRUE(r1.err.empty()) << "quiet run prints nothing: " << r1.err;
  const auto r2 = run_cli({"animate", example->string(), "-o", (dir / "b.gif").string(), "-q"});
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_EQ(slurp(dir / "a.gif"), slurp(dir / "b.gif")) << "same input and options, same bytes";

  const test::DecodedGif gif = test::decode_gif(dir / "a.gif");
  ASSERT_TRUE(gif.ok);
  EXPECT_GE(gif.frames, 24);
  EXPECT_EQ(gif.width, 480);
  EXPECT_EQ(gif.height, 480);
  EXPECT_EQ(gif.loop_count, 0);

  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "a.json"));
  EXPECT_EQ(report["input"]["width"], 480);
  EXPECT_EQ(report["frames"], 24);
  for (const char* k : {"extract", "correspond", "fit", "detail", "render", "encode", "total"}) {
    EXPECT_TRUE(report["timings_ms"].contains(k)) << k;
  }
  EXPECT_GT(report["timings_ms"]["detail"].get<double>(), 0.0)
      << "the detail field is on by default";
  EXPECT_EQ(report["detail"]["forward"]["grid"][0], 100);
  EXPECT_EQ(report["quality"]["foldover_fraction"].get<double>(), 0.0);
  EXPECT_EQ(report["fit"]["kernels"], 18);
  EXPECT_TRUE(report["quality"]["foldover_fraction"].is_number());
  EXPECT_TRUE(report["quality"]["ghosting_mid"].is_number());
  EXPECT_GT(report["output"]["bytes"].get<long long>(), 1000);
  // The drawn boy's head is found above his neck (no face cascade fires on a drawing) and turns:
  // the middle frame ghosts clearly less than a cross-dissolve of the two key poses would.
  EXPECT_EQ(report["part"]["kind"], "head");
  const double ratio = report["quality"]["ghosting_mid"].get<double>() /
                       report["quality"]["crossdissolve_ghosting_mid"].get<double>();
  EXPECT_LT(ratio, 0.65);
}

TEST(RealData, PortraitsAnimateToPngFrames) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  test::ScratchDir dir;
  const fs::path mona = data / "portraits" / "painting_mona-lisa.jpg";
  const auto r = run_cli({"animate", mona.string(), "-o", (dir / "m.png").string(), "--frames", "4", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(dir.files().size(), 4u);
  const cv::Mat first = cv::imread((dir / "m-000.png").string());
  const cv::Mat source = cv::imread(mona.string());
  EXPECT_EQ(first.size(), source.size());
}

}  // namespace
}  // namespace charanim
