#include "charanim/warp/fold_guard.hpp"

#include <gtest/gtest.h>

#include "charanim/render/quality.hpp"

namespace charanim {
namespace {

TEST(FoldGuard, DampsAPlantedFoldJustEnough) {
  // D(x) = −2.5 (x − 50) in a band: det(I + u∇D) = 1 − 2.5u, folds for u ≥ 0.4.
  cv::Mat d(40, 100, CV_32FC2, cv::Scalar(0, 0));
  for (int y = 0; y < 40; ++y)
    for (int x = 30; x < 70; ++x) d.at<cv::Vec2f>(y, x) = cv::Vec2f(-2.5f * (x - 50), 0);
  cv::Mat inside(40, 100, CV_8UC1, cv::Scalar(255));
  const double s = fold_free_scale(d, inside, 0.8);
  EXPECT_NEAR(s, 0.8 * 0.4, 1e-3);
  const cv::Mat damped = d * s;
  const double times[] = {0.0, 0.5, 1.0};
  EXPECT_EQ(foldover_fraction(damped, inside, times), 0.0);
  EXPECT_GT(foldover_fraction(d, inside, times), 0.0);
}

TEST(FoldGuard, LeavesAFoldFreeFieldAlone) {
  cv::Mat d(30, 30, CV_32FC2, cv::Scalar(3, -2));  // a translation never folds
  cv::Mat inside(30, 30, CV_8UC1, cv::Scalar(255));
  EXPECT_EQ(fold_free_scale(d, inside), 1.0);
}

}  // namespace
}  // namespace charanim
