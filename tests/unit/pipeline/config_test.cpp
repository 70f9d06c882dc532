#include "charanim/pipeline/config.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "charanim/core/error.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

TEST(Config, SavesEveryFieldIncludingDefaultsAndTheSeed) {
  const nlohmann::json j = nlohmann::json::parse(config_to_json(AnimateOptions{}));
  EXPECT_EQ(j["seed"], 1);
  EXPECT_EQ(j["schedule"]["frames"], 24);
  EXPECT_EQ(j["schedule"]["loop"], "pingpong");
  EXPECT_EQ(j["fit"]["kernels"], AnimateOptions{}.fit.kernels);
  EXPECT_TRUE(j["extract"].contains("chan_vese"));
  EXPECT_TRUE(j["extract"]["hint_rect"].is_null());
  EXPECT_TRUE(j["format"].is_null());
  EXPECT_EQ(j["background"]["plate"], "inpaint");
  EXPECT_EQ(j["writer"]["gif"]["palette"], "global");
}

TEST(Config, RoundTripsNonDefaultValuesExactly) {
  AnimateOptions o;
  o.seed = 123456789012345ULL;
  o.schedule.frames = 37;
  o.schedule.fps = 1.0 / 3.0;  // not representable in few digits
  o.schedule.loop = LoopMode::once;
  o.schedule.easing = Easing::smooth;
  o.schedule.hold = 3;
  o.fit.kernels = 7;
  o.fit.shape = KernelShape::circular;
  o.fit.loss = RobustLoss::cauchy;
  o.extract.hint_rect = cv::Rect(1, 2, 30, 40);
  o.extract.hint_mask = cv::Mat(9, 7, CV_8U, cv::Scalar(0));
  o.extract.hint_mask.at<std::uint8_t>(3, 4) = 255;
  o.part.mode = PartMode::rect;
  o.part.rect = cv::Rect(5, 6, 7, 8);
  o.background.plate = "#102030";
  o.writer.quality = 55;
  o.writer.gif.palette = GifPalette::per_frame;
  o.writer.sprite_sheet = "s.png";
  o.format = OutputFormat::webp;
  o.second_pose = "b.png";
  const std::string text = config_to_json(o);
  AnimateOptions back;
  apply_config_json(text, back);
  EXPECT_EQ(config_to_json(back), text) << "save → load → save is the identity";
  EXPECT_EQ(back.seed, o.seed);
  EXPECT_EQ(back.schedule.fps, o.schedule.fps) << "doubles round-trip exactly";
  EXPECT_EQ(back.schedule.loop, LoopMode::once);
  EXPECT_EQ(back.fit.shape, KernelShape::circular);
  EXPECT_EQ(*back.extract.hint_rect, cv::Rect(1, 2, 30, 40));
  ASSERT_EQ(back.extract.hint_mask.size(), cv::Size(7, 9));
  EXPECT_EQ(cv::norm(back.extract.hint_mask, o.extract.hint_mask, cv::NORM_INF), 0);
  EXPECT_EQ(back.format, OutputFormat::webp);
  EXPECT_EQ(back.second_pose, std::filesystem::path("b.png"));
}

TEST(Config, PartialFileChangesOnlyItsKeys) {
  AnimateOptions o;
  o.schedule.fps = 30;
  apply_config_json(R"({"schedule": {"frames": 10}, "seed": 5})", o);
  EXPECT_EQ(o.schedule.frames, 10);
  EXPECT_EQ(o.schedule.fps, 30);
  EXPECT_EQ(o.seed, 5u);
}

TEST(Config, UnknownKeysWrongTypesAndBadTextAreUsageErrors) {
  const auto code_of = [](const std::string& text) {
    AnimateOptions o;
    try {
      apply_config_json(text, o);
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
      return e.code();
    }
    return ErrorCode::internal;
  };
  EXPECT_EQ(code_of(R"({"schedule": {"framez": 10}})"), ErrorCode::usage);
  EXPECT_EQ(code_of(R"({"bogus": 1})"), ErrorCode::usage);
  EXPECT_EQ(code_of(R"({"schedule": {"frames": "ten"}})"), ErrorCode::usage);
  EXPECT_EQ(code_of(R"({"schedule": {"loop": "twice"}})"), ErrorCode::usage);
  EXPECT_EQ(code_of(R"({"seed": -1})"), ErrorCode::usage);
  EXPECT_EQ(code_of(R"({"schedule": 3})"), ErrorCode::usage);
  EXPECT_EQ(code_of("{not json"), ErrorCode::usage);
  AnimateOptions o;
  try {
    apply_config_json(R"({"fit": {"kernelz": 3}})", o);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fit.kernelz"), std::string::npos) << e.what();
  }
}

TEST(Config, Files) {
  test::ScratchDir dir;
  AnimateOptions o;
  o.schedule.frames = 11;
  save_config_file(dir / "c.json", o);
  AnimateOptions back;
  load_config_file(dir / "c.json", back);
  EXPECT_EQ(back.schedule.frames, 11);
  EXPECT_THROW(load_config_file(dir / "missing.json", back), Error);
}

}  // namespace
}  // namespace charanim
