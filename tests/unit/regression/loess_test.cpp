#include "charanim/regression/loess.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/regression/erbf.hpp"
#include "charanim/render/frame_renderer.hpp"

namespace charanim {
namespace {

Eigen::MatrixX2d random_points(int n, double lo, double hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(lo, hi);
  Eigen::MatrixX2d p(n, 2);
  for (int i = 0; i < n; ++i) p.row(i) << pos(rng), pos(rng);
  return p;
}

// d(x) = M x + e on every pixel, CV_32FC2.
cv::Mat affine_field(cv::Size size, const Eigen::Matrix2d& m, const Eigen::Vector2d& e) {
  cv::Mat f(size, CV_32FC2);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const Eigen::Vector2d d = m * Eigen::Vector2d(x, y) + e;
      f.at<cv::Vec2f>(y, x) = cv::Vec2f(static_cast<float>(d.x()), static_cast<float>(d.y()));
    }
  return f;
}

TEST(Loess, ReproducesAnAffineMapExactly) {
  Eigen::Matrix2d m;
  m << 0.12, -0.31, 0.27, -0.08;
  const Eigen::Vector2d e(4.5, -2.25);
  // Samples as dense as the grid: about two per grid cell.
  const Eigen::MatrixX2d x = random_points(12000, 0, 240, 7);
  const Eigen::MatrixX2d d = (x * m.transpose()).rowwise() + e.transpose();
  // The shape field deliberately disagrees (zero), so that only the regression can be right;
  // no pseudo-samples of it.
  const cv::Mat zero = cv::Mat::zeros(240, 240, CV_32FC2);
  LoessOptions options;
  options.prior_weight = 0;
  LoessSummary summary;
  const cv::Mat out = loess_detail_field(zero, x, d, cv::Rect(20, 20, 200, 200), options, &summary);
  EXPECT_EQ(summary.fallback, 0);
  const cv::Mat truth = affine_field(out.size(), m, e);
  // Everywhere inside the grid but its outer (blending) cell.
  const int inset = static_cast<int>(std::ceil(summary.spacing_px)) + 1;
  const cv::Rect inner(summary.grid_box.x + inset, summary.grid_box.y + inset,
                       summary.grid_box.width - 2 * inset, summary.grid_box.height - 2 * inset);
  cv::Mat diff;
  cv::absdiff(out(inner), truth(inner), diff);
  double worst = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LT(worst, 1e-3);
}

TEST(Loess, KeepsAnAffineShapeFieldWhereSamplesAreMissing) {
  // Samples in one corner only: the rest of the grid falls back on the shape field, which here
  // is the same affine map, so the result is that map everywhere.
  Eigen::Matrix2d m;
  m << 0.05, 0.02, -0.04, 0.1;
  const Eigen::Vector2d e(-3, 6);
  const Eigen::MatrixX2d x = random_points(400, 0, 60, 3);
  const Eigen::MatrixX2d d = (x * m.transpose()).rowwise() + e.transpose();
  const cv::Mat shape = affine_field({200, 200}, m, e);
  LoessSummary summary;
  const cv::Mat out = loess_detail_field(shape, x, d, cv::Rect(0, 0, 200, 200), {}, &summary);
  EXPECT_GT(summary.fallback, 0);
  cv::Mat diff;
  cv::absdiff(out, shape, diff);
  double worst = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LT(worst, 1e-3);
}

TEST(Loess, RemovesDistortionBelowTheBandwidth) {
  // A translation plus a ripple much finer than the bandwidth: LOESS returns the translation.
  const int n = 16000;  // about two samples per grid cell
  const Eigen::MatrixX2d x = random_points(n, 0, 300, 11);
  Eigen::MatrixX2d d(n, 2);
  for (int i = 0; i < n; ++i)
    d.row(i) << 6 + 1.5 * std::sin(x(i, 1) * 2.1), -4 + 1.5 * std::cos(x(i, 0) * 1.7);
  LoessOptions options;
  options.prior_weight = 0;
  LoessSummary summary;
  const cv::Mat out = loess_detail_field(cv::Mat::zeros(300, 300, CV_32FC2), x, d,
                                         cv::Rect(30, 30, 240, 240), options, &summary);
  const cv::Vec2f mid = out.at<cv::Vec2f>(150, 150);
  EXPECT_NEAR(mid[0], 6, 0.3);
  EXPECT_NEAR(mid[1], -4, 0.3);
}

TEST(Loess, CollinearSamplesAreRegularisedNotSingular) {
  Eigen::MatrixX2d x(50, 2), d(50, 2);
  for (int i = 0; i < 50; ++i) {
    x.row(i) << 100 + i, 100;  // all on one horizontal line
    d.row(i) << 3, 0.05 * i;
  }
  bool regularised = false;
  const Eigen::Vector2d v =
      loess_at(Eigen::Vector2d(125, 110), x, d, Eigen::Vector2d::Zero(),
               Eigen::Matrix2d::Zero(), 20.0, {}, &regularised);
  EXPECT_TRUE(regularised);
  EXPECT_TRUE(v.allFinite());
  EXPECT_NEAR(v.x(), 3, 0.05);
}

TEST(Loess, TexturedSquareMovedByATranslationComesOutTranslated) {
  // A textured square, anchors on its outline moved by (9, −5): ERBF + LOESS give that
  // translation, and the rendered square is the original one shifted, not distorted.
  const cv::Size size(160, 140);
  cv::Mat texture(size, CV_8UC3);
  cv::randu(texture, 0, 255);
  cv::GaussianBlur(texture, texture, {3, 3}, 0.8);
  cv::Mat alpha = cv::Mat::zeros(size, CV_8UC1);
  alpha(cv::Rect(40, 35, 70, 60)).setTo(255);
  Anchors anchors;
  const int per_side = 40, n = 4 * per_side;
  anchors.from.resize(n, 2);
  for (int i = 0; i < per_side; ++i) {
    const double s = 70.0 * i / per_side, r = 60.0 * i / per_side;
    anchors.from.row(i) << 40 + s, 35;
    anchors.from.row(per_side + i) << 110, 35 + r;
    anchors.from.row(2 * per_side + i) << 110 - s, 95;
    anchors.from.row(3 * per_side + i) << 40, 95 - r;
  }
  const Eigen::Vector2d shift(9, -5);
  anchors.to = anchors.from.rowwise() + shift.transpose();
  anchors.weight = Eigen::VectorXd::Ones(n);
  const ErbfField field = fit_erbf(anchors);
  const cv::Mat shape = field.displacement_on_grid(size);
  const cv::Mat detail =
      loess_detail_field(shape, anchors.from, field.evaluate(anchors.from), cv::Rect(40, 35, 70, 60));
  cv::Mat diff;
  cv::absdiff(detail, cv::Scalar(shift.x(), shift.y()), diff);
  double worst = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LT(worst, 0.02);

  KeyPoses poses;
  poses.a = {texture, alpha};
  poses.b = {texture, alpha};
  const FrameRenderer renderer(poses, detail, -detail, cv::Mat(size, CV_8UC3, cv::Scalar::all(0)));
  const cv::Mat moved = renderer.warp(1.0).a;  // A carried all the way
  // Inside the moved square (away from its edge) every pixel is the original one, shifted.
  double err = 0;
  int count = 0;
  for (int y = 35 + 2; y < 95 - 2; ++y)
    for (int x = 40 + 2; x < 110 - 2; ++x) {
      const cv::Vec3b src = texture.at<cv::Vec3b>(y, x);
      const cv::Vec4b dst = moved.at<cv::Vec4b>(y - 5, x + 9);
      for (int c = 0; c < 3; ++c) err += std::abs(src[c] - dst[c]);
      count += 3;
    }
  EXPECT_LT(err / count, 1.0);
}

TEST(Loess, BadOptionsAreUsageErrors) {
  LoessOptions options;
  options.grid = 1;
  try {
    loess_detail_field(cv::Mat::zeros(10, 10, CV_32FC2), Eigen::MatrixX2d(0, 2),
                       Eigen::MatrixX2d(0, 2), cv::Rect(0, 0, 10, 10), options);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::usage);
  }
  options = {};
  options.bandwidth = std::nan("");
  EXPECT_TRUE(options.validate().has_value());
}

}  // namespace
}  // namespace charanim
