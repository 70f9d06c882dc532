#pragma once
// Discrete orthonormal Tchebichef polynomials and moments (Mukundan, Ong & Lee 2001, the paper's
// [14]), used as the appearance descriptor of contour feature blocks (paper §5.2).
//
// t_p(x), x = 0 … N−1, p = 0 … order, orthonormal: Σ_x t_p(x) t_q(x) = δ_pq, computed by the
// three-term recurrence in p for p ≤ 20 (orthonormal to < 1e-11 for every N ≤ 128). That
// recurrence drifts at high orders (it diverges for the full set at N = 64), so rows p > 20 come
// from the recurrence in x (Mukundan 2004) with one Gram–Schmidt clean-up: full sets are
// orthonormal to ~1e-13 for every N ≤ 128 (tested). Moments of an N×N patch f(y, x):
//   T_pq = Σ_x Σ_y t_p(x) t_q(y) f(y, x)   (p along x, q along y),
// and the patch is recovered exactly from the full set (order = N − 1).
// Mirror relation: t_p(N − 1 − x) = (−1)^p t_p(x), so the left–right flip of a patch has moments
// (−1)^p T_pq.

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace charanim {

class TchebichefBasis {
 public:
  // N ≥ 1 samples, polynomials up to `order` (order < N).
  TchebichefBasis(int n, int order);

  int size() const { return n_; }
  int order() const { return order_; }
  // (order + 1) × N matrix, row p = t_p(0 … N−1).
  const Eigen::MatrixXd& polynomials() const { return t_; }

  // Moments T (order + 1) × (order + 1), T(p, q) = T_pq, of an N×N single-channel patch (any
  // depth; converted to double).
  Eigen::MatrixXd moments(const cv::Mat& patch) const;
  Eigen::MatrixXd moments(const Eigen::MatrixXd& patch) const;  // patch(y, x)

  // The patch f(y, x) = Σ_pq T_pq t_p(x) t_q(y) (exact when order = N − 1).
  Eigen::MatrixXd reconstruct(const Eigen::MatrixXd& moments) const;

  // Moments of the left–right mirror of the patch: (−1)^p T_pq.
  static Eigen::MatrixXd mirrored(const Eigen::MatrixXd& moments);

 private:
  int n_;
  int order_;
  Eigen::MatrixXd t_;
};

}  // namespace charanim
