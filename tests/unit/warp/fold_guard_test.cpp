#include "charanim/warp/fold_guard.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "charanim/core/error.hpp"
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

TEST(FoldGuard, RepairsALocalFoldLocally) {
  // A translation everywhere, plus a sharp local bump that folds: two nearby points pulled
  // across each other. The repair removes the fold and keeps the translation far from it.
  const cv::Size size(200, 160);
  cv::Mat d(size, CV_32FC2, cv::Scalar(6, -3));
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const double r2 = (x - 100) * (x - 100) + (y - 80) * (y - 80);
      const double bump = 14 * std::exp(-r2 / (2 * 5.0 * 5.0));  // ∂/∂x reaches −1.7
      d.at<cv::Vec2f>(y, x)[0] += static_cast<float>(bump * (x < 100 ? 1 : -1) * std::min(1.0, std::abs(x - 100) / 3.0));
    }
  cv::Mat inside(size, CV_8UC1, cv::Scalar(255));
  const double times[] = {0.25, 0.5, 0.75, 1.0};
  ASSERT_GT(foldover_fraction(d, inside, times), 0.0);  // the planted fold is found
  cv::Mat repaired = d.clone();
  const FoldRepair r = repair_folds(repaired, inside);
  EXPECT_EQ(foldover_fraction(repaired, inside, times), 0.0);
  EXPECT_GT(r.passes, 0);
  EXPECT_EQ(r.damping, 1.0);  // fixed locally, not by weakening the whole field
  EXPECT_LT(r.repaired_fraction, 0.5);
  EXPECT_GE(r.worst_after, FoldRepairOptions{}.min_jacobian - 1e-6);
  const cv::Vec2f far = repaired.at<cv::Vec2f>(10, 10);
  EXPECT_NEAR(far[0], 6, 1e-4);
  EXPECT_NEAR(far[1], -3, 1e-4);
}

TEST(FoldGuard, AMirrorFoldFallsBackOnGlobalDamping) {
  // A whole region mapped onto its mirror: smoothing cannot fix a constant gradient.
  // (Wide enough that the widest smoothing pass keeps the ramp's gradient in the middle.)
  cv::Mat d(40, 600, CV_32FC2, cv::Scalar(0, 0));
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 600; ++x) d.at<cv::Vec2f>(y, x) = cv::Vec2f(-2.0f * (x - 300), 0);
  cv::Mat inside(40, 600, CV_8UC1, cv::Scalar(255));
  const FoldRepair r = repair_folds(d, inside);
  EXPECT_LT(r.damping, 1.0);
  const double times[] = {0.5, 1.0};
  EXPECT_EQ(foldover_fraction(d, inside, times), 0.0);
}

TEST(FoldGuard, WorstJacobianOfAUniformScaling) {
  // D = −0.5 x: det(I + u∇D) = (1 − 0.5u)², worst at u = 1: 0.25.
  cv::Mat d(20, 20, CV_32FC2);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) d.at<cv::Vec2f>(y, x) = cv::Vec2f(-0.5f * x, -0.5f * y);
  EXPECT_NEAR(worst_jacobian(d).at<float>(10, 10), 0.25, 1e-5);
}

TEST(FoldGuard, OptionsAreValidated) {
  EXPECT_FALSE(FoldRepairOptions{}.validate().has_value());
  FoldRepairOptions o;
  o.min_jacobian = 1.0;  // no field could keep every pixel at the identity's determinant
  EXPECT_TRUE(o.validate().has_value());
  o = {};
  o.min_jacobian = std::nan("");
  EXPECT_TRUE(o.validate().has_value());
  o = {};
  o.passes = -1;
  EXPECT_TRUE(o.validate().has_value());
  cv::Mat d(8, 8, CV_32FC2, cv::Scalar(0, 0));
  const cv::Mat inside(8, 8, CV_8UC1, cv::Scalar(255));
  EXPECT_THROW(repair_folds(d, inside, o), Error);
}

}  // namespace
}  // namespace charanim
