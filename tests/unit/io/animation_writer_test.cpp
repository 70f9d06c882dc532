#include "charanim/io/animation_writer.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "gif_test_support.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

cv::Mat frame(int i, cv::Size size) {
  cv::Mat f(size, CV_8UC4, cv::Scalar(30, 60, 90, 255));
  cv::circle(f, cv::Point(8 + 6 * i, size.height / 2), 6, cv::Scalar(0, 200, 255, 255), cv::FILLED);
  return f;
}

TEST(GifWriter, DecodesWithFrameCountSizeLoopAndDelays) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {64, 48};
  spec.fps = 12;
  auto writer = open_animation_writer(dir / "a.gif", OutputFormat::gif, spec);
  for (int i = 0; i < 7; ++i) writer->push(frame(i, spec.size));
  EXPECT_TRUE(dir.files().size() == 1 && dir.files()[0] != "a.gif") << "only a temporary so far";
  writer->finish();
  EXPECT_EQ(dir.files(), std::vector<std::string>{"a.gif"});
  const test::DecodedGif gif = test::decode_gif(dir / "a.gif");
  ASSERT_TRUE(gif.ok);
  EXPECT_EQ(gif.width, 64);
  EXPECT_EQ(gif.height, 48);
  EXPECT_EQ(gif.frames, 7);
  EXPECT_EQ(gif.loop_count, 0) << "loops forever";
  int total = 0;
  for (int d : gif.delays_cs) {
    EXPECT_TRUE(d == 8 || d == 9) << d;
    total += d;
  }
  EXPECT_NEAR(total, 700.0 / 12.0, 1.0) << "mean rate matches fps";
}

TEST(GifWriter, ColoursSurviveQuantisation) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {40, 30};
  auto writer = open_animation_writer(dir / "c.gif", OutputFormat::gif, spec);
  writer->push(frame(0, spec.size));
  writer->finish();
  const test::DecodedGif gif = test::decode_gif(dir / "c.gif");
  ASSERT_TRUE(gif.ok);
  ASSERT_EQ(gif.rgb.size(), 1u);
  ASSERT_EQ(gif.rgb[0].size(), 40u * 30u * 3u);
  const std::size_t p = 3 * (2 * 40 + 30);  // row 2, column 30: background (B, G, R) = (30, 60, 90)
  EXPECT_NEAR(gif.rgb[0][p], 90, 4);
  EXPECT_NEAR(gif.rgb[0][p + 1], 60, 4);
  EXPECT_NEAR(gif.rgb[0][p + 2], 30, 4);
  const std::size_t q = 3 * (15 * 40 + 8);  // the orange disc (B, G, R) = (0, 200, 255)
  EXPECT_NEAR(gif.rgb[0][q], 255, 6);
  EXPECT_NEAR(gif.rgb[0][q + 1], 200, 6);
}

TEST(GifWriter, AbandonedWriterLeavesNothing) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {16, 16};
  {
    auto writer = open_animation_writer(dir / "x.gif", OutputFormat::gif, spec);
    writer->push(frame(0, spec.size));
  }
  EXPECT_TRUE(dir.files().empty());
}

TEST(PngFramesWriter, NumberedFramesAppearAtFinish) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {20, 10};
  spec.transparent = true;
  auto writer = open_animation_writer(dir / "f.png", OutputFormat::png, spec);
  for (int i = 0; i < 3; ++i) writer->push(frame(i, spec.size));
  writer->finish();
  EXPECT_EQ(dir.files(), (std::vector<std::string>{"f-000.png", "f-001.png", "f-002.png"}));
  cv::Mat back = cv::imread((dir / "f-001.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(back.type(), CV_8UC4);
  EXPECT_EQ(back.size(), cv::Size(20, 10));
}

TEST(OutputFormat, FromPath) {
  EXPECT_EQ(format_from_path("a/b.GIF"), OutputFormat::gif);
  EXPECT_EQ(format_from_path("b.png"), OutputFormat::png);
  EXPECT_THROW(format_from_path("b.xyz"), Error);
  EXPECT_EQ(png_frame_path("dir/out.png", 7), std::filesystem::path("dir/out-007.png"));
}

}  // namespace
}  // namespace charanim
