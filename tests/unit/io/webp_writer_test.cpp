#include "charanim/io/webp_writer.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "decode_test_support.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

cv::Mat frame(int i, cv::Size size, bool transparent) {
  cv::Mat f(size, CV_8UC4, transparent ? cv::Scalar(0, 0, 0, 0) : cv::Scalar(30, 60, 90, 255));
  if (!transparent) {
    for (int y = 0; y < size.height; ++y) f.row(y).setTo(cv::Scalar(30, 60 + y, 90, 255));
  }
  cv::circle(f, cv::Point(12 + 5 * i, size.height / 2), 8, cv::Scalar(0, 200, 255, 255), cv::FILLED);
  return f;
}

TEST(WebpWriter, LosslessRoundTripsEveryFrameExactly) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {61, 37};  // odd sizes: sub-frame offsets are rounded to even
  spec.fps = 12;
  WebpWriter writer(dir / "a.webp", spec, WebpOptions{});
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 6; ++i) frames.push_back(frame(i, spec.size, false));
  frames.push_back(frames.back().clone());  // an unchanged frame still counts
  for (const cv::Mat& f : frames) writer.push(f);
  EXPECT_EQ(dir.files().size(), 1u);
  EXPECT_NE(dir.files()[0], "a.webp") << "only a temporary before finish()";
  writer.finish();
  const test::DecodedWebp webp = test::decode_webp(dir / "a.webp");
  ASSERT_TRUE(webp.ok);
  EXPECT_EQ(webp.width, 61);
  EXPECT_EQ(webp.height, 37);
  EXPECT_EQ(webp.frames, 7);
  EXPECT_EQ(webp.loop_count, 0);
  EXPECT_FALSE(webp.has_alpha);
  ASSERT_EQ(webp.bgra.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(cv::norm(webp.bgra[i], frames[i], cv::NORM_INF), 0) << "frame " << i;
  }
  EXPECT_NEAR(webp.timestamps_ms.back(), 7000.0 / 12, 1) << "mean rate matches fps";
}

TEST(WebpWriter, LossyKeepsFullAlphaAndLoopCount) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {64, 40};
  spec.transparent = true;
  spec.loop_count = 1;
  WebpWriter writer(dir / "t.webp", spec, WebpOptions{}, 80);
  for (int i = 0; i < 4; ++i) {
    cv::Mat f = frame(i, spec.size, true);
    f.at<cv::Vec4b>(2, 2) = cv::Vec4b(10, 20, 30, 100);  // a half-covered pixel
    writer.push(f);
  }
  writer.finish();
  const test::DecodedWebp webp = test::decode_webp(dir / "t.webp");
  ASSERT_TRUE(webp.ok);
  EXPECT_TRUE(webp.has_alpha);
  EXPECT_EQ(webp.loop_count, 1);
  ASSERT_EQ(webp.frames, 4);
  const cv::Mat& last = webp.bgra.back();
  EXPECT_EQ(last.at<cv::Vec4b>(20, 27)[3], 255) << "inside the disc";
  EXPECT_EQ(last.at<cv::Vec4b>(20, 60)[3], 0) << "outside";
  EXPECT_EQ(last.at<cv::Vec4b>(20, 5)[3], 0) << "where the first disc was";
  EXPECT_EQ(last.at<cv::Vec4b>(2, 2)[3], 100) << "8-bit alpha kept";
  EXPECT_NEAR(last.at<cv::Vec4b>(20, 27)[2], 255, 12) << "lossy colour close";
}

TEST(WebpWriter, AbandonedWriterLeavesNothing) {
  test::ScratchDir dir;
  AnimationSpec spec;
  spec.size = {16, 16};
  {
    WebpWriter writer(dir / "x.webp", spec, WebpOptions{});
    writer.push(frame(0, spec.size, false));
  }
  EXPECT_TRUE(dir.files().empty());
}

}  // namespace
}  // namespace charanim
