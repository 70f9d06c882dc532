#include "charanim/contour/contour.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace charanim {
namespace {

TEST(Contour, TracesTheLargestPiece) {
  cv::Mat m = cv::Mat::zeros(100, 100, CV_8UC1);
  cv::circle(m, {50, 50}, 30, 255, cv::FILLED);
  cv::circle(m, {5, 5}, 2, 255, cv::FILLED);
  const Contour c = trace_outer_contour(m);
  ASSERT_GT(c.rows(), 50);
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    EXPECT_NEAR((c.row(i) - Eigen::RowVector2d(50, 50)).norm(), 30, 1.5);
  }
  EXPECT_NEAR(perimeter(c), 2 * M_PI * 30, 0.1 * 2 * M_PI * 30);
}

TEST(Contour, FilledSilhouetteClosesHolesAndOnlyThem) {
  cv::Mat m = cv::Mat::zeros(100, 100, CV_8UC1);
  cv::circle(m, {40, 50}, 30, 255, cv::FILLED);
  cv::circle(m, {40, 50}, 8, 0, cv::FILLED);              // an eye white taken for background
  cv::rectangle(m, {85, 10}, {95, 20}, 100, cv::FILLED);  // a second piece under the threshold
  const cv::Mat f = filled_silhouette(m);
  EXPECT_EQ(f.at<std::uint8_t>(50, 40), 255);
  EXPECT_EQ(f.at<std::uint8_t>(50, 25), 255);
  EXPECT_EQ(f.at<std::uint8_t>(50, 80), 0);
  EXPECT_EQ(f.at<std::uint8_t>(15, 90), 0);
  cv::Mat disc = cv::Mat::zeros(100, 100, CV_8UC1);
  cv::circle(disc, {40, 50}, 30, 255, cv::FILLED);
  EXPECT_LE(cv::countNonZero(f != disc), 0.02 * cv::countNonZero(disc));
}

TEST(Contour, ResamplesAtEvenArcLength) {
  Contour square(4, 2);
  square << 0, 0, 10, 0, 10, 10, 0, 10;
  const Contour r = resample_closed(square, 40);
  ASSERT_EQ(r.rows(), 40);
  for (Eigen::Index i = 0; i < 40; ++i) {
    EXPECT_NEAR((r.row((i + 1) % 40) - r.row(i)).norm(), 1.0, 1e-9);
  }
  EXPECT_TRUE(r.row(0).isApprox(Eigen::RowVector2d(0, 0)));
  EXPECT_GT(signed_area2(square), 0) << "clockwise on screen (y down) is positive";
}

TEST(Contour, SmoothingKeepsACircleRound) {
  Contour circle(100, 2);
  for (int i = 0; i < 100; ++i) circle.row(i) << std::cos(i * 2 * M_PI / 100) * 20, std::sin(i * 2 * M_PI / 100) * 20;
  const Contour s = smooth_closed(circle, 2);
  for (int i = 0; i < 100; ++i) EXPECT_NEAR(s.row(i).norm(), 20, 0.1);
}

}  // namespace
}  // namespace charanim

namespace charanim {
namespace {

TEST(CyclicShift, RecoversAKnownShift) {
  Contour a(50, 2);
  for (int i = 0; i < 50; ++i) a.row(i) << std::cos(i * 0.1257) * 10 + i * 0.01, std::sin(i * 0.1257) * 7;
  Contour b(50, 2);
  for (int i = 0; i < 50; ++i) b.row((i + 13) % 50) = a.row(i);
  EXPECT_EQ(best_cyclic_shift(a, b), 13);
}

}  // namespace
}  // namespace charanim
