#include "charanim/io/mp4_writer.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "decode_test_support.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

cv::Mat frame(int i, cv::Size size) {
  cv::Mat f(size, CV_8UC4, cv::Scalar(200, 120, 40, 255));
  cv::rectangle(f, cv::Rect(4 + 3 * i, 10, 16, 16), cv::Scalar(20, 220, 250, 255), cv::FILLED);
  return f;
}

TEST(Mp4Writer, H264Yuv420pWithFrameCountRateAndEvenSize) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {65, 47};  // odd: padded to 66 × 48
  spec.fps = 15;
  Mp4Writer writer(dir / "a.mp4", spec, Mp4Options{});
  for (int i = 0; i < 9; ++i) writer.push(frame(i, spec.size));
  writer.finish();
  EXPECT_EQ(dir.files(), std::vector<std::string>{"a.mp4"});
  const test::DecodedVideo v = test::decode_video(dir / "a.mp4");
  ASSERT_TRUE(v.ok);
  EXPECT_NE(v.format.find("mp4"), std::string::npos) << v.format;
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.pixel_format, "yuv420p");
  EXPECT_EQ(v.width, 66);
  EXPECT_EQ(v.height, 48);
  EXPECT_NEAR(v.fps, 15.0, 1e-6);
  ASSERT_EQ(v.bgr.size(), 9u);
  // Colours survive (CRF 18): the background and the moving square of the last frame.
  const cv::Vec3b bg = v.bgr.back().at<cv::Vec3b>(40, 60);
  EXPECT_NEAR(bg[0], 200, 8);
  EXPECT_NEAR(bg[2], 40, 8);
  const cv::Vec3b sq = v.bgr.back().at<cv::Vec3b>(18, 4 + 24 + 8);
  EXPECT_NEAR(sq[1], 220, 10);
}

TEST(Mp4Writer, RefusesAlphaAndMapsQualityToCrf) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {32, 32};
  spec.transparent = true;
  try {
    Mp4Writer writer(dir / "t.mp4", spec, Mp4Options{});
    FAIL() << "accepted a transparent animation";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::usage);
  }
  EXPECT_TRUE(dir.files().empty());
  EXPECT_EQ(Mp4Writer::crf_for_quality(-1), 18);
  EXPECT_EQ(Mp4Writer::crf_for_quality(100), 0);
  EXPECT_EQ(Mp4Writer::crf_for_quality(0), 51);
}

}  // namespace
}  // namespace charanim
