#include "charanim/render/quality.hpp"

#include <gtest/gtest.h>

namespace charanim {
namespace {

TEST(Foldover, FindsAPlantedFold) {
  // D(x) = −2.5 (x − 50) in a band: x ↦ x + D folds (det = 1 − 2.5 t < 0 for t > 0.4).
  cv::Mat d(40, 100, CV_32FC2, cv::Scalar(0, 0));
  for (int y = 0; y < 40; ++y)
    for (int x = 40; x < 60; ++x) d.at<cv::Vec2f>(y, x) = cv::Vec2f(-2.5f * (x - 50), 0);
  cv::Mat inside(40, 100, CV_8UC1, cv::Scalar(255));
  const double ts_early[] = {0.0, 0.2, 0.3};
  const double ts_all[] = {0.0, 0.5, 1.0};
  EXPECT_EQ(foldover_fraction(d, inside, ts_early), 0.0);
  const double f = foldover_fraction(d, inside, ts_all);
  EXPECT_GT(f, 0.15);
  EXPECT_LT(f, 0.25);
}

TEST(Ghosting, IdenticalLayersHaveNone) {
  cv::Mat a(10, 10, CV_8UC4, cv::Scalar(20, 40, 60, 255));
  EXPECT_EQ(layer_ghosting(a, a), 0.0);
  cv::Mat b(10, 10, CV_8UC4, cv::Scalar(30, 50, 70, 255));
  EXPECT_NEAR(layer_ghosting(a, b), 10.0, 1e-9);
  cv::Mat empty = cv::Mat::zeros(10, 10, CV_8UC4);
  EXPECT_LT(layer_ghosting(a, empty), 0) << "no common pixels";
}

TEST(TemporalJump, RatioOfLargestToMedian) {
  const double steady[] = {2, 2, 2, 2};
  EXPECT_DOUBLE_EQ(temporal_jump(steady), 1.0);
  const double jump[] = {1, 1, 1, 8};
  EXPECT_DOUBLE_EQ(temporal_jump(jump), 8.0);
}

}  // namespace
}  // namespace charanim
