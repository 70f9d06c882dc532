#include "charanim/contour/curvature.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace charanim {
namespace {

// A circle of radius r sampled at arc length ≈ `spacing`, clockwise on screen (y down) unless
// `counter_clockwise`.
Contour circle(double r, double spacing, bool counter_clockwise = false) {
  const int n = std::max(8, static_cast<int>(std::lround(2 * M_PI * r / spacing)));
  Contour c(n, 2);
  for (int i = 0; i < n; ++i) {
    const double t = (counter_clockwise ? -1.0 : 1.0) * 2 * M_PI * i / n;
    c.row(i) << 100 + r * std::cos(t), 80 + r * std::sin(t);
  }
  return c;
}

TEST(Curvature, CircleGivesOneOverRadiusWhateverTheSampling) {
  for (double r : {6.0, 20.0, 75.0}) {
    for (double spacing : {0.5, 1.0, 2.0, 4.0}) {
      for (double window : {4.0, 8.0}) {
        const Contour c = circle(r, spacing);
        ASSERT_GT(signed_area2(c), 0) << "clockwise on screen";
        const Eigen::VectorXd k = turning_curvature(c, window);
        ASSERT_EQ(k.size(), c.rows());
        for (Eigen::Index i = 0; i < k.size(); ++i) {
          EXPECT_NEAR(k(i), 1.0 / r, 0.03 / r) << "r " << r << " spacing " << spacing << " i " << i;
        }
      }
    }
  }
}

TEST(Curvature, SignFollowsTheDirectionOfTravel) {
  const Eigen::VectorXd cw = turning_curvature(circle(30, 1.5), 8);
  const Eigen::VectorXd ccw = turning_curvature(circle(30, 1.5, true), 8);
  EXPECT_GT(cw.minCoeff(), 0);
  EXPECT_LT(ccw.maxCoeff(), 0);
  EXPECT_NEAR(cw.mean(), -ccw.mean(), 1e-9);
}

TEST(Curvature, StraightEdgesAreFlatAndCornersPeak) {
  // A clockwise 40×40 square at spacing 1: κ = 0 away from the corners, a positive peak at each.
  Contour square(4, 2);
  square << 0, 0, 40, 0, 40, 40, 0, 40;
  const Contour c = resample_closed(square, 160);
  const Eigen::VectorXd k = turning_curvature(c, 4);
  for (int corner = 0; corner < 4; ++corner) {
    const int at = corner * 40;
    EXPECT_GT(k(at), 0.2) << "corner " << corner;
    for (int d = -40 / 2 + 6; d <= 40 / 2 - 6; ++d) {
      if (d > -6 && d < 6) continue;
      EXPECT_NEAR(k(((at + d) % 160 + 160) % 160), 0.0, 1e-12);
    }
  }
  // The turning over a corner run integrates to the corner's angle, π/2.
  double total = 0;
  for (int d = -8; d <= 8; ++d) total += k(((40 + d) % 160 + 160) % 160) * 1.0;
  EXPECT_NEAR(total, M_PI / 2, 0.05);
}

TEST(Curvature, TracedDiscIsScaleAware) {
  // A rasterised disc, traced, lightly smoothed and resampled, as the correspondence stage does.
  for (int r : {15, 40}) {
    cv::Mat m = cv::Mat::zeros(120, 120, CV_8UC1);
    cv::circle(m, {60, 60}, r, 255, cv::FILLED);
    Contour c = smooth_closed(trace_outer_contour(m), 2);
    if (signed_area2(c) < 0) c = c.colwise().reverse().eval();
    c = resample_closed(c, static_cast<int>(perimeter(c) / 2.0));
    const Eigen::VectorXd k = turning_curvature(c, 8);
    EXPECT_NEAR(k.mean(), 1.0 / r, 0.05 / r) << "r " << r;
    EXPECT_NEAR(k.maxCoeff(), 1.0 / r, 0.5 / r) << "r " << r;
  }
}

TEST(Curvature, TinyContoursGiveZeros) {
  Contour two(2, 2);
  two << 0, 0, 1, 1;
  EXPECT_EQ(turning_curvature(two, 8).size(), 2);
  EXPECT_EQ(turning_curvature(two, 8).norm(), 0.0);
  // A triangle: the window is clamped to one sample, every vertex turns by 2π/3 clockwise.
  Contour tri(3, 2);
  tri << 0, 0, 10, 0, 5, 8.660254037844386;
  const Eigen::VectorXd k = turning_curvature(tri, 100);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(k(i), (2 * M_PI / 3) / 10.0, 1e-9);
}

}  // namespace
}  // namespace charanim
