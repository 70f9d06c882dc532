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

cv::Mat transparent_frame(int i, cv::Size size) {
  cv::Mat f(size, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  cv::circle(f, cv::Point(10 + 4 * i, size.height / 2), 7, cv::Scalar(40, 180, 250, 255), cv::FILLED);
  return f;
}

std::vector<std::uint8_t> rgb_at(const test::DecodedGif& gif, int frame, int x, int y) {
  const std::size_t p = 3 * (static_cast<std::size_t>(y) * gif.width + x);
  const auto& f = gif.rgb[static_cast<std::size_t>(frame)];
  return {f[p], f[p + 1], f[p + 2]};
}

TEST(GifWriter, GlobalAndPerFramePalettesDecodeToTheSameFrames) {
  for (GifPalette palette : {GifPalette::global, GifPalette::per_frame}) {
    test::ScratchDir dir;
    AnimationSpec spec;
    spec.size = {64, 48};
    WriterOptions options;
    options.gif.palette = palette;
    auto writer = open_animation_writer(dir / "p.gif", OutputFormat::gif, spec, options);
    writer->add_palette_sample(frame(0, spec.size));
    for (int i = 0; i < 5; ++i) writer->push(frame(i, spec.size));
    writer->finish();
    const test::DecodedGif gif = test::decode_gif(dir / "p.gif");
    ASSERT_TRUE(gif.ok);
    EXPECT_EQ(gif.global_palette, palette == GifPalette::global);
    ASSERT_EQ(gif.frames, 5);
    for (int i = 0; i < 5; ++i) {
      // Disc centre of frame i is orange, the place the disc left is background again.
      const auto disc = rgb_at(gif, i, 8 + 6 * i, 24);
      EXPECT_NEAR(disc[0], 255, 8) << i;
      EXPECT_NEAR(disc[1], 200, 8) << i;
      const auto bg = rgb_at(gif, i, 60, 3);
      EXPECT_NEAR(bg[0], 90, 4) << i;
      if (i > 0) {
        const auto left = rgb_at(gif, i, 8 + 6 * (i - 1) - 5, 24);
        EXPECT_NEAR(left[2], 30, 6) << "uncovered background, frame " << i;
      }
    }
  }
}

TEST(GifWriter, UnchangedPixelsCostNothing) {
  // A still background with a small moving disc: later frames are cropped to what changed,
  // so the file is far smaller than the same frames written whole.
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {160, 120};
  cv::Mat texture(spec.size, CV_8UC4);
  cv::randu(texture, 0, 255);
  texture.forEach<cv::Vec4b>([](cv::Vec4b& p, const int*) { p[3] = 255; });
  auto writer = open_animation_writer(dir / "s.gif", OutputFormat::gif, spec);
  for (int i = 0; i < 8; ++i) {
    cv::Mat f = texture.clone();
    cv::circle(f, cv::Point(20 + 10 * i, 60), 6, cv::Scalar(0, 0, 255, 255), cv::FILLED);
    writer->push(f);
  }
  writer->finish();
  const auto bytes = std::filesystem::file_size(dir / "s.gif");
  EXPECT_LT(bytes, 2.0 * 160 * 120) << "about one whole frame plus small patches";
  const test::DecodedGif gif = test::decode_gif(dir / "s.gif");
  ASSERT_EQ(gif.frames, 8);
  EXPECT_NEAR(rgb_at(gif, 7, 90, 60)[0], 255, 10) << "disc of the last frame";
}

TEST(GifWriter, TransparentFramesHaveBinaryAlphaAndClearBetweenFrames) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {64, 32};
  spec.transparent = true;
  spec.loop_count = 1;
  auto writer = open_animation_writer(dir / "t.gif", OutputFormat::gif, spec);
  for (int i = 0; i < 4; ++i) writer->push(transparent_frame(i, spec.size));
  writer->finish();
  const test::DecodedGif gif = test::decode_gif(dir / "t.gif");
  ASSERT_TRUE(gif.ok);
  EXPECT_EQ(gif.loop_count, -1) << "plays once: no NETSCAPE loop extension";
  ASSERT_EQ(gif.frames, 4);
  const auto alpha = [&](int f, int x, int y) { return gif.alpha[static_cast<std::size_t>(f)][static_cast<std::size_t>(y) * 64 + x]; };
  EXPECT_EQ(alpha(3, 22, 16), 255) << "inside the disc";
  EXPECT_EQ(alpha(3, 60, 2), 0) << "outside";
  EXPECT_EQ(alpha(3, 4, 16), 0) << "where frame 0's disc was: cleared";
}

TEST(NullWriter, AcceptsFramesAndWritesNothing) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {16, 16};
  auto writer = open_animation_writer(dir / "n.null", OutputFormat::null, spec);
  for (int i = 0; i < 3; ++i) writer->push(frame(i, spec.size));
  writer->finish();
  EXPECT_TRUE(writer->outputs().empty());
  EXPECT_TRUE(dir.files().empty());
}

TEST(WriterOptions, Validation) {
  WriterOptions o;
  EXPECT_FALSE(o.validate());
  o.quality = 101;
  EXPECT_TRUE(o.validate());
  o = WriterOptions{};
  o.mp4.preset = "warp-speed";
  EXPECT_TRUE(o.validate());
  o = WriterOptions{};
  o.gif.dithering = 2;
  EXPECT_TRUE(o.validate());
}

TEST(OutputFormat, FromPath) {
  EXPECT_EQ(format_from_path("a/b.GIF"), OutputFormat::gif);
  EXPECT_EQ(format_from_path("b.png"), OutputFormat::png);
  EXPECT_EQ(format_from_path("b.webp"), OutputFormat::webp);
  EXPECT_EQ(format_from_path("b.MP4"), OutputFormat::mp4);
  EXPECT_THROW(format_from_path("b.xyz"), Error);
  EXPECT_THROW(format_from_path("b.null"), Error) << "null only by --format";
  EXPECT_EQ(parse_output_format("null"), OutputFormat::null);
  EXPECT_EQ(extension_of(OutputFormat::webp), ".webp");
  EXPECT_EQ(png_frame_path("dir/out.png", 7), std::filesystem::path("dir/out-007.png"));
}

}  // namespace
}  // namespace charanim
