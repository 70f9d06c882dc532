#pragma once
// Matching key pose A's feature blocks to key pose B's under their spatial structure (paper §5.2,
// Fig. 6, and DESIGN "Orientation must be kept").
//
// Every assignment of A's blocks to distinct B candidates (or to "unmatched") is scored by
//   appearance: descriptor distance (in mirror mode the smaller of the direct distance and the
//               distance to the mirrored B patch, so that a feature can find its mirrored twin),
//   structure:  how much the pairwise offsets between matched blocks change from A to B,
//   path:       the length of each block's move (short paths are preferred),
//   crossing:   a large penalty for two matched blocks whose straight paths cross,
// and the cheapest assignment is found by exhaustive search (five blocks make that cheap).

#include <optional>
#include <string>
#include <vector>

#include "charanim/correspond/feature_blocks.hpp"

namespace charanim {

struct BlockMatchOptions {
  bool mirror_aware = true;       // compare with mirrored B patches too (mirror key poses)
  double appearance_weight = 1.0;  // weight of descriptor distance (descriptors have unit norm)
  double structure_weight = 1.0;   // weight of the mean relative change of pairwise offsets
  double path_weight = 0.5;        // weight of path length / part diagonal
  double crossing_penalty = 10.0;  // cost added per pair of crossing paths
  double unmatched_cost = 1.0;     // cost of leaving an A block unmatched
  double part_diagonal = 0;        // length that normalises path lengths (0 = from the blocks)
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
