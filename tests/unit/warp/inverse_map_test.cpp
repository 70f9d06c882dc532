#include "charanim/warp/inverse_map.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace charanim {
namespace {

cv::Mat smooth_field(cv::Size size) {
  cv::Mat d(size, CV_32FC2);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      d.at<cv::Vec2f>(y, x) = cv::Vec2f(6 * std::sin(y / 40.0f), 4 * std::cos(x / 35.0f));
  return d;
}

TEST(InverseWarpMap, RoundTripWithinAFractionOfAPixel) {
  const cv::Mat d = smooth_field({160, 120});
  const double t = 0.7;
  const cv::Mat map = inverse_warp_map(d, t);
  double worst = 0;
  for (int y = 10; y < 110; y += 7)
    for (int x = 10; x < 150; x += 7) {
      const cv::Vec2f src = map.at<cv::Vec2f>(y, x);  // x with x + t·D(x) = q
      const cv::Vec2f dd = sample_field(d, src[0], src[1]);
      const double qx = src[0] + t * dd[0], qy = src[1] + t * dd[1];
      worst = std::max(worst, std::hypot(qx - x, qy - y));
    }
  EXPECT_LT(worst, 0.05);
}

TEST(InverseWarpMap, ZeroTimeIsIdentity) {
  const cv::Mat map = inverse_warp_map(smooth_field({40, 30}), 0.0);
  EXPECT_EQ(map.at<cv::Vec2f>(17, 23), cv::Vec2f(23, 17));
}

TEST(RemapLayer, TranslationMovesContent) {
  cv::Mat layer = cv::Mat::zeros(20, 20, CV_8UC4);
  layer.at<cv::Vec4b>(10, 5) = cv::Vec4b(255, 255, 255, 255);
  cv::Mat d(20, 20, CV_32FC2, cv::Scalar(3, 0));
  const cv::Mat out = remap_layer(layer, inverse_warp_map(d, 1.0, {1}));
  EXPECT_EQ(out.at<cv::Vec4b>(10, 8)[3], 255);
  EXPECT_EQ(out.at<cv::Vec4b>(10, 5)[3], 0);
}

TEST(InverseWarpMap, OptionsAreValidated) {
  EXPECT_FALSE(InverseMapOptions{}.validate().has_value());
  InverseMapOptions o;
  o.lattice_step = 0;
  EXPECT_TRUE(o.validate().has_value());
  o.lattice_step = 65;
  EXPECT_TRUE(o.validate().has_value());
  o.lattice_step = 1;
  EXPECT_FALSE(o.validate().has_value());
}

}  // namespace
}  // namespace charanim
