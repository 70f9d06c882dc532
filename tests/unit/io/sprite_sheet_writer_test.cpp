#include "charanim/io/sprite_sheet_writer.hpp"

#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "support/test_support.hpp"

namespace charanim {
namespace {

cv::Mat frame(int i, cv::Size size) {
  cv::Mat f(size, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  cv::putText(f, std::to_string(i), {2, size.height - 4}, cv::FONT_HERSHEY_PLAIN, 1.0,
              cv::Scalar(255, 255, 255, 255));
  f(cv::Rect(0, 0, 4, 4)).setTo(cv::Scalar(10 * i, 0, 255, 255));
  return f;
}

TEST(SpriteSheetWriter, GridOfFramesAndTheirRectangles) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {24, 16};
  spec.transparent = true;
  spec.frames = 7;  // 3 columns × 3 rows, two empty cells
  spec.fps = 10;
  auto writer = open_animation_writer(dir / "f.png", OutputFormat::png, spec,
                                      WriterOptions{.sprite_sheet = (dir / "sheet.png").string()});
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 7; ++i) frames.push_back(frame(i, spec.size));
  for (const cv::Mat& f : frames) writer->push(f);
  writer->finish();
  EXPECT_EQ(writer->outputs().size(), 9u) << "7 frames, the sheet and its JSON";

  const cv::Mat sheet = cv::imread((dir / "sheet.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(sheet.type(), CV_8UC4);
  EXPECT_EQ(sheet.size(), cv::Size(72, 48));
  std::ifstream in(dir / "sheet.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["image"], "sheet.png");
  EXPECT_EQ(j["columns"], 3);
  ASSERT_EQ(j["frames"].size(), 7u);
  int total_ms = 0;
  for (int i = 0; i < 7; ++i) {
    const auto& r = j["frames"][static_cast<std::size_t>(i)];
    const cv::Rect rect(r["x"], r["y"], r["w"], r["h"]);
    EXPECT_EQ(cv::norm(sheet(rect), frames[static_cast<std::size_t>(i)], cv::NORM_INF), 0) << i;
    total_ms += r["duration_ms"].get<int>();
  }
  EXPECT_EQ(total_ms, 700);
  EXPECT_EQ(cv::countNonZero(sheet(cv::Rect(24, 32, 48, 16)).reshape(1)), 0) << "empty cells";
}

TEST(SpriteSheetWriter, Layout) {
  EXPECT_EQ(sprite_sheet_layout(1, {5, 5}).columns, 1);
  const SpriteSheetLayout l = sprite_sheet_layout(48, {10, 20});
  EXPECT_EQ(l.columns, 7);
  EXPECT_EQ(l.rows, 7);
  EXPECT_EQ(l.sheet, cv::Size(70, 140));
  EXPECT_EQ(sprite_sheet_json_path("a/s.png"), std::filesystem::path("a/s.json"));
}

}  // namespace
}  // namespace charanim
