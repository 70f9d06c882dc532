#include "charanim/core/anchors.hpp"

namespace charanim {

void Anchors::append(const Anchors& other) {
  const Eigen::Index n = size(), m = other.size();
  from.conservativeResize(n + m, Eigen::NoChange);
  to.conservativeResize(n + m, Eigen::NoChange);
  weight.conservativeResize(n + m);
  from.bottomRows(m) = other.from;
  to.bottomRows(m) = other.to;
  weight.tail(m) = other.weight;
}

}  // namespace charanim
