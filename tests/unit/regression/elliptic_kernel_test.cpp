#include "charanim/regression/elliptic_kernel.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace charanim {
namespace {

TEST(EllipticKernel, CircularAndElongated) {
  EllipticKernel k;
  k.center = {10, 10};
  k.sigma = 2;
  EXPECT_DOUBLE_EQ(k({10, 10}), 1.0);
  EXPECT_NEAR(k({12, 10}), std::exp(-0.5), 1e-12);
  k.aspect = 2;  // long along θ = 0 (x): standard deviation σa = 4 along x, σ/a = 1 across
  EXPECT_NEAR(k({14, 10}), std::exp(-0.5), 1e-12);
  EXPECT_NEAR(k({10, 11}), std::exp(-0.5), 1e-12);
  k.theta = M_PI / 2;  // long along y
  EXPECT_NEAR(k({10, 14}), std::exp(-0.5), 1e-12);
  EXPECT_NEAR(k({11, 10}), std::exp(-0.5), 1e-12);
}

TEST(EllipticKernel, PrecisionMatchesDistance) {
  const EllipticKernel k{{3, -2}, 0.7, 5.0, 2.5};
  const Eigen::Vector2d u(7, 4);
  const Eigen::Vector2d d = u - k.center;
  EXPECT_NEAR(d.dot(k.precision() * d), k.distance2(u), 1e-12);
}

// Central differences with step h; the truncation error is O(h²) ≈ 1e-10 relative here.
double central(const std::function<double(double)>& f, double x, double h = 1e-5) {
  return (f(x + h) - f(x - h)) / (2 * h);
}

void expect_relative(double analytic, double numeric, double scale) {
  EXPECT_NEAR(analytic, numeric, 1e-6 * std::max(scale, 1e-12))
      << "analytic " << analytic << " numeric " << numeric;
}

TEST(EllipticKernel, ParameterDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-20, 20), ang(-3, 3), ls(0.5, 3), la(-1.5, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    const double p[5] = {pos(rng), pos(rng), ls(rng), ang(rng), la(rng)};
    const Eigen::Vector2d u(pos(rng), pos(rng));
    auto make = [](const double* q) {
      return EllipticKernel{{q[0], q[1]}, q[3], std::exp(q[2]), std::exp(q[4])};
    };
    const KernelJet jet = kernel_jet(make(p), u);
    EXPECT_NEAR(jet.value, make(p)(u), 1e-15);
    const double scale = jet.d_params.cwiseAbs().maxCoeff() + jet.value;
    for (int c = 0; c < 5; ++c) {
      const double numeric = central(
          [&](double x) {
            double q[5];
            std::copy(p, p + 5, q);
            q[c] = x;
            return make(q)(u);
          },
          p[c]);
      expect_relative(jet.d_params(c), numeric, scale);
    }
  }
}

TEST(EllipticKernel, SpatialGradientMatchesFiniteDifferences) {
  const EllipticKernel k{{1, 2}, 0.4, 6.0, 1.8};
  for (const Eigen::Vector2d u : {Eigen::Vector2d(3, 5), Eigen::Vector2d(-4, 1), Eigen::Vector2d(8, -3)}) {
    const Eigen::Vector2d g = kernel_gradient(k, u);
    const double scale = g.cwiseAbs().maxCoeff() + k(u);
    expect_relative(g.x(), central([&](double x) { return k(Eigen::Vector2d(x, u.y())); }, u.x()), scale);
    expect_relative(g.y(), central([&](double y) { return k(Eigen::Vector2d(u.x(), y)); }, u.y()), scale);
  }
}

TEST(EllipticKernel, CurvatureBoundHolds) {
  const EllipticKernel k{{0, 0}, 0.9, 4.0, 3.0};
  const double bound = k.curvature_bound();
  double worst = 0;
  const double h = 1e-3;
  for (double x = -15; x <= 15; x += 0.25)
    for (double y = -15; y <= 15; y += 0.25) {
      const Eigen::Vector2d u(x, y), ex(h, 0), ey(0, h);
      worst = std::max(worst, std::abs(k(u + ex) - 2 * k(u) + k(u - ex)) / (h * h));
      worst = std::max(worst, std::abs(k(u + ey) - 2 * k(u) + k(u - ey)) / (h * h));
    }
  EXPECT_LE(worst, bound * 1.0001);
  EXPECT_GT(worst, 0.3 * bound);  // and it is not absurdly loose
}

}  // namespace
}  // namespace charanim
