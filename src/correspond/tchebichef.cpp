#include "charanim/correspond/tchebichef.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core/eigen.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

TchebichefBasis::TchebichefBasis(int n, int order) : n_(n), order_(order) {
  CHARANIM_ASSERT(n >= 1);
  CHARANIM_ASSERT(order >= 0 && order < n);
  const double N = n;
  t_.resize(order + 1, n);
  // Orthonormal Tchebichef polynomials (Mukundan, Ong & Lee 2001, the paper's [14]; the same
  // orthonormal recurrence is analysed in Mukundan 2004, "Some computational aspects of discrete
  // orthonormal moments"). Initial terms: t_0(x) = 1/√N,
  // t_1(x) = (2x + 1 − N) √(3 / (N (N² − 1))).
  t_.row(0).setConstant(1.0 / std::sqrt(N));
  if (order >= 1) {
    const double c1 = std::sqrt(3.0 / (N * (N * N - 1.0)));
    for (int x = 0; x < n; ++x) t_(1, x) = (2.0 * x + 1.0 - N) * c1;
  }
  // Three-term recurrence in p (p ≥ 2): t_p(x) = (α1 x + α2) t_{p−1}(x) + α3 t_{p−2}(x),
  //   α1 = (2/p) √((4p² − 1) / (N² − p²)),
  //   α2 = ((1 − N)/p) √((4p² − 1) / (N² − p²)),
  //   α3 = ((1 − p)/p) √((2p + 1) / (2p − 3)) √((N² − (p − 1)²) / (N² − p²)).
  // It runs on the first half of x only; the second half follows from the symmetry
  // t_p(N − 1 − x) = (−1)^p t_p(x), which halves the work and makes the mirror relation of the
  // moments exact to the last bit.
  //
  // The recurrence in p loses orthonormality at high orders (measured: 3e-8 at N = 32, p = 31;
  // 7e-4 at N = 48, p = 47; it diverges at N = 64, p = 63), while it stays below 1e-12 for
  // p ≤ 20 and every N ≤ 128. So rows above kPRecurrenceMaxOrder come from the recurrence in x
  // instead (Mukundan 2004, §III), which is stable for the full set:
  //   t_p(0) = −√((N − p)/(N + p)) √((2p + 1)/(2p − 1)) t_{p−1}(0),
  //   t_p(1) = (1 + p(1 + p)/(1 − N)) t_p(0),
  //   t_p(x) = γ1 t_p(x − 1) + γ2 t_p(x − 2),  x = 2 … ⌈N/2⌉ − 1,
  //   γ1 = (−p(p + 1) − (2x − 1)(x − N − 1) − x) / (x (N − x)),
  //   γ2 = (x − 1)(x − N − 1) / (x (N − x)).
  // Both compute the same polynomials; the tests check that they agree where both are accurate.
  // The descriptors (order 6) use the recurrence in p alone.
  constexpr int kPRecurrenceMaxOrder = 20;
  const int half = (n + 1) / 2;
  for (int p = 2; p <= std::min(order, kPRecurrenceMaxOrder); ++p) {
    const double pp = p;
    const double root = std::sqrt((4.0 * pp * pp - 1.0) / (N * N - pp * pp));
    const double a1 = (2.0 / pp) * root;
    const double a2 = ((1.0 - N) / pp) * root;
    const double a3 = ((1.0 - pp) / pp) * std::sqrt((2.0 * pp + 1.0) / (2.0 * pp - 3.0)) *
                      std::sqrt((N * N - (pp - 1.0) * (pp - 1.0)) / (N * N - pp * pp));
    for (int x = 0; x < half; ++x) t_(p, x) = (a1 * x + a2) * t_(p - 1, x) + a3 * t_(p - 2, x);
  }
  if (order > kPRecurrenceMaxOrder) {
    double t0 = t_(kPRecurrenceMaxOrder, 0);  // t_p(0) by its own recurrence in p
    for (int p = kPRecurrenceMaxOrder + 1; p <= order; ++p) {
      const double pp = p;
      t0 *= -std::sqrt((N - pp) / (N + pp)) * std::sqrt((2.0 * pp + 1.0) / (2.0 * pp - 1.0));
      t_(p, 0) = t0;
      if (half > 1) t_(p, 1) = (1.0 + pp * (1.0 + pp) / (1.0 - N)) * t0;
      for (int x = 2; x < half; ++x) {
        const double xx = x;
        const double g1 = (-pp * (pp + 1.0) - (2.0 * xx - 1.0) * (xx - N - 1.0) - xx) / (xx * (N - xx));
        const double g2 = ((xx - 1.0) * (xx - N - 1.0)) / (xx * (N - xx));
        t_(p, x) = g1 * t_(p, x - 1) + g2 * t_(p, x - 2);
      }
    }
  }
  for (int p = 1; p <= order; ++p) {
    // Odd polynomials vanish at the centre of an odd-length range.
    if (p % 2 == 1 && n % 2 == 1) t_(p, n / 2) = 0.0;
  }
  // The recurrence in x drifts too where p is close to a small N (measured: 1.5e-6 at N = 22,
  // p = 21; 2e-10 at N = 32, p = 31). One modified Gram–Schmidt pass over those rows, against
  // the lower rows of the same parity (the others are orthogonal by symmetry), removes the
  // drift; the rows are already orthonormal to ~1e-6, so it changes them only at that level and
  // keeps them polynomials of their degree. Inner products are taken on the first half of x
  // with the centre of an odd range counted once.
  auto half_dot = [&](int p, int q) {
    double s = 0;
    for (int x = 0; x < n / 2; ++x) s += 2.0 * t_(p, x) * t_(q, x);
    if (n % 2 == 1) s += t_(p, n / 2) * t_(q, n / 2);
    return s;
  };
  for (int p = kPRecurrenceMaxOrder + 1; p <= order; ++p) {
    for (int q = p % 2; q < p; q += 2) {
      const double d = half_dot(p, q);
      for (int x = 0; x < half; ++x) t_(p, x) -= d * t_(q, x);
    }
    const double norm = std::sqrt(half_dot(p, p));
    for (int x = 0; x < half; ++x) t_(p, x) /= norm;
  }
  for (int p = 1; p <= order; ++p) {
    const double sign = (p % 2 == 0) ? 1.0 : -1.0;
    for (int x = half; x < n; ++x) t_(p, x) = sign * t_(p, n - 1 - x);
  }
}

Eigen::MatrixXd TchebichefBasis::moments(const Eigen::MatrixXd& patch) const {
  CHARANIM_ASSERT(patch.rows() == n_ && patch.cols() == n_);
  // T_pq = Σ_x Σ_y t_p(x) t_q(y) f(y, x), i.e. T = t Fᵀ tᵀ with F(y, x) and t(p, x).
  return t_ * patch.transpose() * t_.transpose();
}

Eigen::MatrixXd TchebichefBasis::moments(const cv::Mat& patch) const {
  CHARANIM_ASSERT(patch.channels() == 1);
  CHARANIM_ASSERT(patch.rows == n_ && patch.cols == n_);
  cv::Mat f;
  patch.convertTo(f, CV_64F);
  Eigen::MatrixXd m;
  cv::cv2eigen(f, m);
  return moments(m);
}

Eigen::MatrixXd TchebichefBasis::reconstruct(const Eigen::MatrixXd& moments) const {
  CHARANIM_ASSERT(moments.rows() == order_ + 1 && moments.cols() == order_ + 1);
  // f(y, x) = Σ_pq T_pq t_p(x) t_q(y), i.e. Fᵀ = tᵀ T t.
  return (t_.transpose() * moments * t_).transpose();
}

Eigen::MatrixXd TchebichefBasis::mirrored(const Eigen::MatrixXd& moments) {
  // f'(y, x) = f(y, N − 1 − x) ⇒ T'_pq = Σ t_p(N − 1 − x) … = (−1)^p T_pq.
  Eigen::MatrixXd out = moments;
  for (Eigen::Index p = 1; p < out.rows(); p += 2) out.row(p) = -out.row(p);
  return out;
}

}  // namespace charanim
