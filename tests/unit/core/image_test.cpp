#include "charanim/core/image.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "charanim/core/anchors.hpp"
#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {
namespace {

TEST(Image, ToBgraCarriesAlphaAndDefaultsToOpaque) {
  cv::Mat bgr(2, 3, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat alpha(2, 3, CV_8UC1, cv::Scalar(77));
  cv::Mat with = to_bgra(bgr, alpha);
  EXPECT_EQ(with.at<cv::Vec4b>(1, 2), cv::Vec4b(1, 2, 3, 77));
  cv::Mat without = to_bgra(bgr, cv::Mat());
  EXPECT_EQ(without.at<cv::Vec4b>(0, 0), cv::Vec4b(1, 2, 3, 255));
  EXPECT_NE(with.data, bgr.data);
}

TEST(Image, IsConstant) {
  cv::Mat a(4, 4, CV_8UC1, cv::Scalar(255));
  EXPECT_TRUE(is_constant(a, 255));
  a.at<uchar>(2, 3) = 254;
  EXPECT_FALSE(is_constant(a, 255));
}

TEST(Image, ResizeMaskKeepsASmoothBinaryBoundary) {
  cv::Mat small(50, 60, CV_8U, cv::Scalar(0)), big(150, 180, CV_8U, cv::Scalar(0));
  cv::circle(small, {30, 25}, 15, cv::Scalar(255), cv::FILLED);
  cv::circle(big, {91, 76}, 45, cv::Scalar(255), cv::FILLED);  // the same disk, 3× (pixel centres)
  const cv::Mat up = resize_mask(small, big.size());
  ASSERT_EQ(up.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero((up != 0) & (up != 255)), 0);
  // Nearest-neighbour scaling leaves 3-pixel steps; the bilinear threshold follows the circle.
  cv::Mat nearest;
  cv::resize(small, nearest, big.size(), 0, 0, cv::INTER_NEAREST);
  EXPECT_LT(cv::countNonZero(up != big), cv::countNonZero(nearest != big));
  EXPECT_LT(cv::countNonZero(up != big), 0.03 * cv::countNonZero(big));
  EXPECT_EQ(cv::countNonZero(resize_mask(small, small.size()) != small), 0);
}

// Around one pixel: exactly the lattice points at Euclidean distance ≤ r; around a shape, every
// pixel within r of it and no other (checked against the distance to each shape pixel).
TEST(Image, WithinDistanceIsTheEuclideanDisc) {
  cv::Mat dot(101, 101, CV_8U, cv::Scalar(0));
  dot.at<uchar>(50, 50) = 255;
  for (double r : {1.0, 2.5, 7.0, 30.0}) {
    const cv::Mat near = within_distance(dot, r);
    for (int y = 0; y < near.rows; ++y)
      for (int x = 0; x < near.cols; ++x) {
        const double d = std::hypot(x - 50, y - 50);
        ASSERT_EQ(near.at<uchar>(y, x), d <= r ? 255 : 0) << "r " << r << " at " << x << "," << y;
      }
  }
  cv::Mat shape(60, 80, CV_8U, cv::Scalar(0));
  cv::rectangle(shape, {10, 12}, {30, 20}, cv::Scalar(255), cv::FILLED);
  cv::circle(shape, {60, 40}, 6, cv::Scalar(255), cv::FILLED);
  std::vector<cv::Point> on;
  cv::findNonZero(shape, on);
  const cv::Mat near = within_distance(shape, 9.0);
  for (int y = 0; y < shape.rows; ++y)
    for (int x = 0; x < shape.cols; ++x) {
      double best = 1e9;
      for (const cv::Point& p : on) best = std::min(best, std::hypot(x - p.x, y - p.y));
      ASSERT_EQ(near.at<uchar>(y, x), best <= 9.0 ? 255 : 0) << x << "," << y;
    }
  EXPECT_EQ(cv::countNonZero(within_distance(cv::Mat(20, 20, CV_8U, cv::Scalar(0)), 5.0)), 0);
}

// What a dilation and an erosion by OpenCV's elliptic element tell apart, pixel for pixel, for
// small and large radii, on blobs that touch the picture's edges and on a single pixel.
TEST(Image, NearBothLabelsIsWhereDilationAndErosionDiffer) {
  cv::Mat blobs(120, 160, CV_8U, cv::Scalar(0));
  cv::RNG rng(3);
  for (int i = 0; i < 12; ++i)
    cv::ellipse(blobs, {rng.uniform(-10, 170), rng.uniform(-10, 130)},
                {rng.uniform(2, 30), rng.uniform(2, 30)}, rng.uniform(0, 180), 0, 360,
                cv::Scalar(255), cv::FILLED);
  cv::Mat dot(40, 40, CV_8U, cv::Scalar(0));
  dot.at<uchar>(20, 20) = 255;
  for (const cv::Mat* m : {&blobs, &dot})
    for (int r : {0, 1, 2, 5, 13, 38}) {
      const cv::Mat se = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1});
      cv::Mat grown, shrunk;
      cv::dilate(*m, grown, se);
      cv::erode(*m, shrunk, se);
      const cv::Mat expected = grown != shrunk;
      if (r > 0) ASSERT_GT(cv::countNonZero(expected), 0);  // r = 0: the element is one pixel
      EXPECT_EQ(cv::countNonZero(near_both_labels(*m, r) != expected), 0) << "r " << r;
    }
  EXPECT_EQ(cv::countNonZero(near_both_labels(cv::Mat(30, 30, CV_8U, cv::Scalar(255)), 4)), 0);
}

TEST(Image, ToLabAgreesWithOpenCvOnEveryLevelAndRandomColours) {
  // Every grey level and every primary ramp, then random colours: the hand-written conversion
  // must give OpenCV's float COLOR_BGR2Lab to well within a just-noticeable difference (≈ 1–2
  // units). They are not equal: OpenCV's float path interpolates tables (mid grey 120 gives
  // L 50.24 there, 50.43 by the formula), this one evaluates the formulas.
  cv::Mat bgr(8, 256, CV_8UC3);
  for (int v = 0; v < 256; ++v) {
    const auto u = static_cast<std::uint8_t>(v);
    bgr.at<cv::Vec3b>(0, v) = {u, u, u};
    bgr.at<cv::Vec3b>(1, v) = {u, 0, 0};
    bgr.at<cv::Vec3b>(2, v) = {0, u, 0};
    bgr.at<cv::Vec3b>(3, v) = {0, 0, u};
  }
  cv::RNG rng(7);
  rng.fill(bgr.rowRange(4, 8), cv::RNG::UNIFORM, 0, 256);
  cv::Mat f, expected;
  bgr.convertTo(f, CV_32F, 1.0 / 255.0);
  cv::cvtColor(f, expected, cv::COLOR_BGR2Lab);
  const cv::Mat lab = to_lab(bgr);
  ASSERT_EQ(lab.type(), CV_32FC3);
  ASSERT_EQ(lab.size(), bgr.size());
  double worst = 0;
  const cv::Mat diff = cv::abs(lab - expected);
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LT(worst, 0.5) << "largest L, a or b difference";
  EXPECT_NEAR(lab.at<cv::Vec3f>(0, 255)[0], 100.0f, 0.01f);  // white
  EXPECT_NEAR(lab.at<cv::Vec3f>(0, 0)[0], 0.0f, 0.01f);      // black
  EXPECT_NEAR(lab.at<cv::Vec3f>(0, 120)[0], 50.43f, 0.01f);  // 116 · (((120/255 + 0.055)/1.055)^2.4)^(1/3) − 16
  const cv::Vec3f red = lab.at<cv::Vec3f>(3, 255);           // sRGB red: L*a*b* (53.24, 80.09, 67.20)
  EXPECT_NEAR(red[0], 53.24f, 0.02f);
  EXPECT_NEAR(red[1], 80.09f, 0.05f);
  EXPECT_NEAR(red[2], 67.20f, 0.05f);
}

TEST(Anchors, AppendAndReverse) {
  Anchors a{Eigen::MatrixX2d::Zero(2, 2), Eigen::MatrixX2d::Ones(2, 2), Eigen::VectorXd::Ones(2)};
  Anchors b{Eigen::MatrixX2d::Constant(1, 2, 5), Eigen::MatrixX2d::Constant(1, 2, 6),
            Eigen::VectorXd::Constant(1, 0.5)};
  a.append(b);
  ASSERT_EQ(a.size(), 3);
  EXPECT_EQ(a.from(2, 0), 5);
  EXPECT_EQ(a.weight(2), 0.5);
  const Anchors r = a.reversed();
  EXPECT_EQ(r.from(2, 1), 6);
  EXPECT_EQ(r.displacement()(0, 0), -1);
}

struct DemoOptions {
  int count = 3;
  double rate = 1.0;
  std::optional<std::string> validate() const {
    return first_problem({check_range("count", count, 1, 10), check_range("rate", rate, 0.0, 2.0)});
  }
};

TEST(Options, ValidationNamesTheBadField) {
  DemoOptions ok;
  EXPECT_FALSE(ok.validate());
  DemoOptions bad_count;
  bad_count.count = 0;
  ASSERT_TRUE(bad_count.validate());
  EXPECT_NE(bad_count.validate()->find("count"), std::string::npos);
  DemoOptions nan_rate;
  nan_rate.rate = std::nan("");
  ASSERT_TRUE(nan_rate.validate());
  EXPECT_NE(nan_rate.validate()->find("finite"), std::string::npos);
  try {
    ensure_valid(bad_count);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::usage);
    EXPECT_EQ(e.exit_code(), 2);
  }
}

}  // namespace
}  // namespace charanim
