#pragma once
// Anchor pairs: the correspondences between key pose A and key pose B that the regression
// stages fit. Row i of `from` (in A's pixels) moves to row i of `to` (in B's pixels).

#include <Eigen/Core>

namespace charanim {

struct Anchors {
  Eigen::MatrixX2d from;   // n × 2, (x, y) in A
  Eigen::MatrixX2d to;     // n × 2, (x, y) in B
  Eigen::VectorXd weight;  // n, confidence > 0

  Eigen::Index size() const { return from.rows(); }
  bool empty() const { return from.rows() == 0; }

  // Displacements to − from, n × 2.
  Eigen::MatrixX2d displacement() const { return to - from; }

  // The same pairs with A and B exchanged (for the B → A field).
  Anchors reversed() const { return Anchors{to, from, weight}; }

  // Appends another set.
  void append(const Anchors& other);
};

}  // namespace charanim
