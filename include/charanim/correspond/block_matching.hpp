#pragma once
// Matching key pose A's feature blocks to key pose B's under their spatial structure (paper §5.2,
// Fig. 6; orientation must be kept).
//
// Every assignment of A's blocks to distinct B candidates (or to "unmatched") is scored by
//   appearance: descriptor distance (in mirror mode the smaller of the direct distance and the
//               distance to the mirrored B patch, so that a feature can find its mirrored twin),
//   structure:  how much the pairwise offsets between matched blocks change from A to B: the
//               mean over matched pairs (i, k) of
//               min(1, ‖(b_l − b_j) − (a_k − a_i)‖ / max(‖a_k − a_i‖, 1 px)),
//   path:       the length of each block's move (short paths are preferred),
//   crossing:   a large penalty for two matched blocks whose straight paths cross,
//   orientation: the fraction of triangles of matched blocks whose orientation flips from A to
//               B (nearly collinear ones skipped). Pairwise offsets alone cannot tell a layout
//               from its mirror image, and in mirror mode the mirrored layout is always on offer
//               with perfect (mirrored) appearance: a reflection, never reachable,
// and the cheapest assignment is found by exhaustive search (five blocks make that cheap): each
// A block is tried with each of its four best B candidates (by appearance + path) and with
// "unmatched", pruned by a lower bound (the appearance, path, unmatched and crossing terms only
// grow as blocks are assigned). The search visits at most 5^|A| assignments: meant for a
// handful of A blocks.

#include <optional>
#include <string>
#include <vector>

#include "charanim/correspond/feature_blocks.hpp"

namespace charanim {

// What the matching needs to know of the key poses (set by correspond() from them).
struct BlockMatchOptions {
  bool mirror_aware = true;   // compare with mirrored B patches too (mirror key poses)
  double part_diagonal = 0;   // length that normalises path lengths (0 = from the blocks)
  std::optional<std::string> validate() const;
};

struct BlockMatch {
  int a = -1;                      // index into A's blocks
  int b = -1;                      // index into B's blocks
  bool mirrored = false;           // matched through the mirrored B patch
  double appearance = 0;           // descriptor distance used
};

struct BlockMatching {
  std::vector<BlockMatch> matches;  // one per matched A block
  double cost = 0;                  // total cost of the chosen assignment
};

// Best assignment of `a` blocks to `b` blocks. Deterministic; independent of the order in which
// B's candidates are listed (ties broken by position).
BlockMatching match_blocks(const std::vector<FeatureBlock>& a, const std::vector<FeatureBlock>& b,
                           const BlockMatchOptions& options = {});

// True when the segments p0→p1 and q0→q1 cross (proper intersection).
bool segments_cross(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& q0,
                    const Eigen::Vector2d& q1);

}  // namespace charanim
