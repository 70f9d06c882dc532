#include "charanim/regression/erbf.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "charanim/core/error.hpp"

namespace charanim {
namespace {

Anchors grid_anchors(const std::function<Eigen::Vector2d(const Eigen::Vector2d&)>& move) {
  Anchors a;
  const int n = 15 * 15;
  a.from.resize(n, 2);
  a.to.resize(n, 2);
  a.weight = Eigen::VectorXd::Ones(n);
  int k = 0;
  for (int j = 0; j < 15; ++j)
    for (int i = 0; i < 15; ++i, ++k) {
      const Eigen::Vector2d p(10 + 7 * i, 5 + 6 * j);
      a.from.row(k) = p.transpose();
      a.to.row(k) = move(p).transpose();
    }
  return a;
}

TEST(EllipticKernel, CircularAndElongated) {
  EllipticKernel k;
  k.center = {10, 10};
  k.sigma = 2;
  EXPECT_DOUBLE_EQ(k({10, 10}), 1.0);
  EXPECT_NEAR(k({12, 10}), std::exp(-0.5), 1e-12);
  k.aspect = 2;  // long along θ = 0 (x)
  EXPECT_NEAR(k({14, 10}), std::exp(-0.5), 1e-12);
  EXPECT_NEAR(k({10, 11}), std::exp(-0.5), 1e-12);
  k.theta = M_PI / 2;  // long along y
  EXPECT_NEAR(k({10, 14}), std::exp(-0.5), 1e-12);
}

TEST(FitErbf, AffineDisplacementIsExactWithZeroKernels) {
  const Anchors a = grid_anchors([](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(1.02 * p.x() - 0.1 * p.y() + 3, 0.05 * p.x() + 0.97 * p.y() - 2);
  });
  ErbfOptions o;
  o.kernels = 0;
  FitSummary s;
  const ErbfField f = fit_erbf(a, o, &s);
  EXPECT_LT(s.rms_px, 1e-9);
  EXPECT_LT(fit_rms(f, a), 1e-9);
}

TEST(FitErbf, KernelsReduceTheResidualOfALocalBump) {
  const Anchors a = grid_anchors([](const Eigen::Vector2d& p) {
    const double bump = 6 * std::exp(-((p - Eigen::Vector2d(60, 50)).squaredNorm()) / (2 * 15 * 15));
    return Eigen::Vector2d(p.x() + bump, p.y());
  });
  ErbfOptions none;
  none.kernels = 0;
  ErbfOptions some;
  some.kernels = 18;
  FitSummary s0, s1;
  fit_erbf(a, none, &s0);
  fit_erbf(a, some, &s1);
  EXPECT_LT(s1.rms_px, 0.5 * s0.rms_px);
  EXPECT_TRUE(std::isfinite(s1.rms_px));
}

TEST(FitErbf, DegenerateInputsNeverGiveNaN) {
  Anchors line;
  line.from.resize(20, 2);
  line.to.resize(20, 2);
  line.weight = Eigen::VectorXd::Ones(20);
  for (int i = 0; i < 20; ++i) {
    line.from.row(i) << i, 2 * i;
    line.to.row(i) << i + 1, 2 * i;
  }
  FitSummary s;
  const ErbfField f = fit_erbf(line, {}, &s);
  EXPECT_TRUE(f.evaluate(Eigen::Vector2d(3, 50)).allFinite());
  Anchors nan = line;
  nan.to(3, 1) = std::nan("");
  EXPECT_THROW(fit_erbf(nan), Error);
  EXPECT_THROW(fit_erbf(Anchors{}), Error);
}

TEST(DisplacementOnGrid, MatchesExactEvaluation) {
  const Anchors a = grid_anchors([](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(p.x() + 4 * std::sin(p.y() / 30), p.y() + 3 * std::cos(p.x() / 25));
  });
  const ErbfField f = fit_erbf(a);
  const cv::Mat grid = f.displacement_on_grid({130, 100}, 4);
  double worst = 0;
  for (int y = 0; y < 100; y += 3)
    for (int x = 0; x < 130; x += 3) {
      const Eigen::Vector2d e = f.evaluate(Eigen::Vector2d(x, y));
      const cv::Vec2f g = grid.at<cv::Vec2f>(y, x);
      worst = std::max(worst, (e - Eigen::Vector2d(g[0], g[1])).norm());
    }
  EXPECT_LT(worst, 0.05);
}

}  // namespace
}  // namespace charanim
