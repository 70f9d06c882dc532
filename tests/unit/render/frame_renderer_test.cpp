#include "charanim/render/frame_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace charanim {
namespace {

struct Scene {
  KeyPoses poses;
  cv::Mat d_ab, d_ba;
};

// A textured disc that moves right and bends, in a frame much larger than it.
Scene scene() {
  Scene s;
  const cv::Size size(320, 240);
  cv::Mat bgr(size, CV_8UC3);
  cv::randu(bgr, 0, 255);
  cv::Mat alpha = cv::Mat::zeros(size, CV_8UC1);
  cv::circle(alpha, {120, 110}, 40, 255, cv::FILLED);
  cv::GaussianBlur(alpha, alpha, {5, 5}, 1.2);  // soft edge
  s.poses.a = {bgr, alpha};
  cv::Mat alpha_b = cv::Mat::zeros(size, CV_8UC1);
  cv::circle(alpha_b, {140, 112}, 40, 255, cv::FILLED);
  s.poses.b = {bgr.clone(), alpha_b};
  s.d_ab.create(size, CV_32FC2);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const float g = std::exp(-((x - 120.f) * (x - 120.f) + (y - 110.f) * (y - 110.f)) / (2 * 60.f * 60.f));
      s.d_ab.at<cv::Vec2f>(y, x) = cv::Vec2f(20 * g, 2 * g * std::sin(x / 30.f));
    }
  s.d_ba = -s.d_ab;
  return s;
}

TEST(FrameRenderer, RenderEqualsTheFullFrameCompositeOfItsLayers) {
  // render() warps and blends only the pixels the layers can reach; the result must be the same
  // bytes as blending the full-frame layers.
  const Scene s = scene();
  for (const cv::Mat& plate : {cv::Mat(s.poses.a.bgr.size(), CV_8UC3, cv::Scalar(30, 160, 90)),
                               cv::Mat(s.poses.a.bgr.size(), CV_8UC4, cv::Scalar(30, 160, 90, 100)),
                               cv::Mat(s.poses.a.bgr.size(), CV_8UC4, cv::Scalar::all(0))}) {
    const FrameRenderer renderer(s.poses, s.d_ab, s.d_ba, plate);
    for (double t : {0.0, 0.3, 0.5, 1.0}) {
      const cv::Mat fast = renderer.render(t, t);
      const cv::Mat full = renderer.composite(renderer.warp(t), t);
      ASSERT_EQ(fast.size(), full.size());
      EXPECT_EQ(cv::norm(fast, full, cv::NORM_INF), 0) << "t = " << t << ", plate channels " << plate.channels();
    }
  }
}

TEST(FrameRenderer, EndFramesAreTheKeyPosesOverThePlate) {
  const Scene s = scene();
  const cv::Mat plate(s.poses.a.bgr.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  const FrameRenderer renderer(s.poses, s.d_ab, s.d_ba, plate);
  const cv::Mat first = renderer.render(0, 0);
  // Inside the disc (alpha 255) the first frame is A's colour exactly.
  const cv::Vec4b p = first.at<cv::Vec4b>(110, 120);
  const cv::Vec3b a = s.poses.a.bgr.at<cv::Vec3b>(110, 120);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(p[c], a[c]);
  // Far from both discs the frame is the plate.
  EXPECT_EQ(first.at<cv::Vec4b>(230, 310), cv::Vec4b(0, 0, 0, 255));
}

TEST(FrameRenderer, OpaqueCompositeIsTheFixedPointOverFormulaAtEveryPixel) {
  // The blend over an opaque plate runs 16 pixels at a time and the rest of a row one by one;
  // both must give, at every pixel, colour = (wa·A + wb·B + 128) >> 8 (premultiplied) plus
  // ⌊(plate·(255 − alpha) + 127) / 255⌋. A width of 37 exercises both paths on every row.
  const cv::Size size(37, 9);
  cv::Mat la(size, CV_8UC4), lb(size, CV_8UC4), plate(size, CV_8UC3);
  cv::randu(la, 0, 256);
  cv::randu(lb, 0, 256);
  cv::randu(plate, 0, 256);
  for (cv::Mat* layer : {&la, &lb})  // premultiplied: colour ≤ alpha
    layer->forEach<cv::Vec4b>([](cv::Vec4b& p, const int*) {
      for (int c = 0; c < 3; ++c) p[c] = std::min(p[c], p[3]);
    });
  la.at<cv::Vec4b>(0, 0) = cv::Vec4b(255, 255, 255, 255);  // the extremes
  lb.at<cv::Vec4b>(0, 0) = cv::Vec4b(255, 255, 255, 255);
  la.at<cv::Vec4b>(0, 1) = cv::Vec4b(0, 0, 0, 0);
  lb.at<cv::Vec4b>(0, 1) = cv::Vec4b(0, 0, 0, 0);
  plate.at<cv::Vec3b>(0, 1) = cv::Vec3b(255, 255, 255);
  KeyPoses poses;
  poses.a = {plate, cv::Mat(size, CV_8UC1, cv::Scalar(255))};
  poses.b = poses.a;
  const cv::Mat zero(size, CV_32FC2, cv::Scalar::all(0));
  const FrameRenderer renderer(poses, zero, zero, plate);
  for (double w : {0.0, 0.3, 0.5, 1.0}) {
    const cv::Mat out = renderer.composite({la, lb}, w);
    const int wb = static_cast<int>(std::lround(w * 256)), wa = 256 - wb;
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        const cv::Vec4b a = la.at<cv::Vec4b>(y, x), b = lb.at<cv::Vec4b>(y, x);
        const cv::Vec3b g = plate.at<cv::Vec3b>(y, x);
        const int keep = 255 - ((wa * a[3] + wb * b[3] + 128) >> 8);
        for (int c = 0; c < 3; ++c) {
          const int expected = std::min(255, ((wa * a[c] + wb * b[c] + 128) >> 8) + (g[c] * keep + 127) / 255);
          ASSERT_EQ(out.at<cv::Vec4b>(y, x)[c], expected) << "w " << w << " at " << x << "," << y << " channel " << c;
        }
        ASSERT_EQ(out.at<cv::Vec4b>(y, x)[3], 255);
      }
  }
}

TEST(FrameRenderer, RenderIntoReusesItsBufferAndGivesTheSameFrames) {
  const Scene s = scene();
  const cv::Mat plate(s.poses.a.bgr.size(), CV_8UC3, cv::Scalar(30, 160, 90));
  const FrameRenderer renderer(s.poses, s.d_ab, s.d_ba, plate);
  cv::Mat frame;
  renderer.render_into(0.2, 0.2, frame);
  const std::uint8_t* buffer = frame.data;
  for (double t : {0.9, 0.5, 0.0, 1.0}) {  // the rest of the frame is rewritten every time
    renderer.render_into(t, t, frame);
    EXPECT_EQ(frame.data, buffer);
    EXPECT_EQ(cv::norm(frame, renderer.render(t, t), cv::NORM_INF), 0) << "t = " << t;
  }
  // A buffer another Mat still shares is left alone: the frame gets a buffer of its own.
  const cv::Mat kept = frame;
  const cv::Mat before = kept.clone();
  renderer.render_into(0.4, 0.4, frame);
  EXPECT_NE(frame.data, kept.data);
  EXPECT_EQ(cv::norm(kept, before, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace charanim
