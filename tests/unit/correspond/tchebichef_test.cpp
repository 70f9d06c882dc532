#include "charanim/correspond/tchebichef.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/QR>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace charanim {
namespace {

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

TEST(Tchebichef, PolynomialsAreOrthonormalUpToN128Order20) {
  double worst = 0;
  for (int n = 1; n <= 128; ++n) {
    const int order = std::min(20, n - 1);
    const TchebichefBasis basis(n, order);
    const Eigen::MatrixXd& t = basis.polynomials();
    ASSERT_EQ(t.rows(), order + 1);
    ASSERT_EQ(t.cols(), n);
    const double err =
        (t * t.transpose() - Eigen::MatrixXd::Identity(order + 1, order + 1)).cwiseAbs().maxCoeff();
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-9) << "N " << n;
  }
  RecordProperty("worst_orthonormality_error", sci(worst));
}

TEST(Tchebichef, MatchesGramSchmidtOfMonomials) {
  // Orthonormal polynomials on {0 … N−1} with a positive leading coefficient are unique: the
  // rows must equal the QR factor of the Vandermonde matrix (signs fixed to t_p's leading sign).
  const int n = 12, order = 7;
  const TchebichefBasis basis(n, order);
  Eigen::MatrixXd v(n, order + 1);
  for (int x = 0; x < n; ++x)
    for (int p = 0; p <= order; ++p) v(x, p) = std::pow((x - 5.5) / 5.5, p);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(v);
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(n, order + 1);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(order + 1).triangularView<Eigen::Upper>();
  for (int p = 0; p <= order; ++p) {
    const double sign = r(p, p) > 0 ? 1.0 : -1.0;  // make the leading coefficient positive
    for (int x = 0; x < n; ++x) EXPECT_NEAR(basis.polynomials()(p, x), sign * q(x, p), 1e-12);
  }
  // And the closed forms of the first two.
  for (int x = 0; x < n; ++x) {
    EXPECT_NEAR(basis.polynomials()(0, x), 1 / std::sqrt(12.0), 1e-15);
    EXPECT_NEAR(basis.polynomials()(1, x), (2.0 * x + 1 - n) * std::sqrt(3.0 / (n * (n * n - 1.0))),
                1e-15);
  }
}

TEST(Tchebichef, FullSetsAreOrthonormalUpToN128) {
  // High orders come from the recurrence in x: the full set stays orthonormal.
  double worst = 0;
  for (int n : {21, 22, 32, 33, 48, 64, 100, 127, 128}) {
    const TchebichefBasis basis(n, n - 1);
    const Eigen::MatrixXd& t = basis.polynomials();
    const double err = (t * t.transpose() - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff();
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-9) << "N " << n;
  }
  RecordProperty("worst_full_set_orthonormality_error", sci(worst));
}

TEST(Tchebichef, RecurrencesInPAndXAgree) {
  // Where the recurrence in p is accurate (N = 128, p ≤ 40: orthonormal to 1e-13), rows above
  // 20 computed by the recurrence in x must equal it.
  const int n = 128, order = 40;
  const double N = n;
  Eigen::MatrixXd t(order + 1, n);
  for (int x = 0; x < n; ++x) {
    t(0, x) = 1 / std::sqrt(N);
    t(1, x) = (2.0 * x + 1 - N) * std::sqrt(3 / (N * (N * N - 1)));
  }
  for (int p = 2; p <= order; ++p) {
    const double r = std::sqrt((4.0 * p * p - 1) / (N * N - p * p));
    const double a3 = ((1.0 - p) / p) * std::sqrt((2.0 * p + 1) / (2.0 * p - 3)) *
                      std::sqrt((N * N - (p - 1.0) * (p - 1.0)) / (N * N - p * p));
    for (int x = 0; x < n; ++x)
      t(p, x) = ((2.0 / p) * r * x + ((1 - N) / p) * r) * t(p - 1, x) + a3 * t(p - 2, x);
  }
  const TchebichefBasis basis(n, order);
  EXPECT_LT((basis.polynomials() - t).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Tchebichef, PolynomialsAreSymmetricOrAntisymmetric) {
  const TchebichefBasis basis(37, 36);
  const Eigen::MatrixXd& t = basis.polynomials();
  for (int p = 0; p <= 36; ++p)
    for (int x = 0; x < 37; ++x) EXPECT_EQ(t(p, 36 - x), (p % 2 ? -1.0 : 1.0) * t(p, x));
}

TEST(Tchebichef, FullMomentSetReconstructsThePatch) {
  cv::RNG rng(7);
  for (int n : {1, 2, 5, 16, 32, 64}) {
    cv::Mat patch(n, n, CV_8UC1);
    rng.fill(patch, cv::RNG::UNIFORM, 0, 256);
    const TchebichefBasis basis(n, n - 1);
    const Eigen::MatrixXd t = basis.moments(patch);
    ASSERT_EQ(t.rows(), n);
    const Eigen::MatrixXd back = basis.reconstruct(t);
    double err = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) err = std::max(err, std::abs(back(y, x) - patch.at<uchar>(y, x)));
    EXPECT_LT(err, 1e-9) << "N " << n;
  }
}

TEST(Tchebichef, MomentsFollowTheDefinition) {
  // T_pq = Σ_x Σ_y t_p(x) t_q(y) f(y, x), p along x: a patch varying only along x has T_p0 only.
  const int n = 9;
  const TchebichefBasis basis(n, 4);
  Eigen::MatrixXd f(n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) f(y, x) = 3.0 * x + 0.5 * y * y - x * y;
  const Eigen::MatrixXd t = basis.moments(f);
  const Eigen::MatrixXd& tp = basis.polynomials();
  for (int p = 0; p <= 4; ++p) {
    for (int q = 0; q <= 4; ++q) {
      double s = 0;
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) s += tp(p, x) * tp(q, y) * f(y, x);
      EXPECT_NEAR(t(p, q), s, 1e-10);
    }
  }
  Eigen::MatrixXd along_x(n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) along_x(y, x) = x * x;
  const Eigen::MatrixXd tx = basis.moments(along_x);
  EXPECT_GT(std::abs(tx(1, 0)), 1);
  EXPECT_NEAR(tx.rightCols(4).cwiseAbs().maxCoeff(), 0, 1e-10);
}

TEST(Tchebichef, FlipRelation) {
  cv::RNG rng(11);
  for (int n : {8, 31, 32}) {
    cv::Mat patch(n, n, CV_32FC1);
    rng.fill(patch, cv::RNG::UNIFORM, -50.0, 200.0);
    cv::Mat flipped;
    cv::flip(patch, flipped, 1);
    for (int order : {1, 6, std::min(20, n - 1)}) {
      const TchebichefBasis basis(n, order);
      const Eigen::MatrixXd expected = TchebichefBasis::mirrored(basis.moments(patch));
      const Eigen::MatrixXd got = basis.moments(flipped);
      EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-9) << "N " << n << " order " << order;
      // Mirroring twice is the identity; an up–down flip does not change the sign of odd p.
      EXPECT_EQ(TchebichefBasis::mirrored(expected), basis.moments(patch));
      cv::Mat upside;
      cv::flip(patch, upside, 0);
      if (order >= 1) {
        EXPECT_GT((basis.moments(upside) - expected).cwiseAbs().maxCoeff(), 1e-3);
      }
    }
  }
}

}  // namespace
}  // namespace charanim
