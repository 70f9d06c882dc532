#include "charanim/correspond/block_matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> BlockMatchOptions::validate() const {
  return check_range("part_diagonal", part_diagonal, 0.0, 1e9);
}

bool segments_cross(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& q0,
                    const Eigen::Vector2d& q1) {
  auto orient = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    const double o = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    return (o > 0) - (o < 0);
  };
  // Proper intersection: each segment's ends lie strictly on opposite sides of the other's line.
  return orient(p0, p1, q0) * orient(p0, p1, q1) < 0 && orient(q0, q1, p0) * orient(q0, q1, p1) < 0;
}

namespace {

// The weights of the assignment cost's terms (see the header), chosen so that no one term
// dominates: descriptors have unit norm and paths are measured against the part's diagonal.
constexpr double kAppearanceWeight = 1.0;  // descriptor distance
constexpr double kStructureWeight = 1.0;   // mean relative change of pairwise offsets
constexpr double kPathWeight = 0.5;        // path length / part diagonal
constexpr double kCrossingPenalty = 10.0;  // per pair of crossing paths: practically forbidden
constexpr double kUnmatchedCost = 1.0;     // an A block left unmatched
constexpr double kOrientationWeight = 2.0;  // fraction of matched-block triangles that flip
// B candidates kept per A block before the exhaustive search (the best by appearance + path):
// keeps the search small when B lists many more blocks than A.
constexpr int kCandidatesPerBlock = 4;

struct Option {
  int b = -1;  // canonical B index, −1 = unmatched
  double unary = 0;
  double appearance = 0;
  bool mirrored = false;
};

class Search {
 public:
  Search(const std::vector<FeatureBlock>& a, const std::vector<Eigen::Vector2d>& pb,
         std::vector<std::vector<Option>> options)
      : a_(a), pb_(pb), options_(std::move(options)), n_(static_cast<int>(a.size())) {
    // Lower bound on the unary cost still to come after block i.
    rest_.assign(n_ + 1, 0.0);
    for (int i = n_ - 1; i >= 0; --i) {
      double best = std::numeric_limits<double>::infinity();
      for (const Option& op : options_[i]) best = std::min(best, op.unary);
      rest_[i] = rest_[i + 1] + best;
    }
    choice_.assign(n_, 0);
    best_choice_.assign(n_, 0);
    used_.assign(pb_.size(), false);
  }

  void run() { visit(0, 0.0); }
  double best_cost() const { return best_; }
  const Option& chosen(int i) const { return options_[i][best_choice_[i]]; }

 private:
  const Eigen::Vector2d& target(int i) const { return pb_[options_[i][choice_[i]].b]; }
  bool matched(int i) const { return options_[i][choice_[i]].b >= 0; }

  // Mean relative change of the pairwise offsets among matched blocks.
  double structure() const {
    double sum = 0;
    int pairs = 0;
    for (int i = 0; i < n_; ++i) {
      if (!matched(i)) continue;
      for (int k = i + 1; k < n_; ++k) {
        if (!matched(k)) continue;
        const Eigen::Vector2d da = a_[k].position - a_[i].position;
        const Eigen::Vector2d db = target(k) - target(i);
        // Capped at 1: a pair whose offset changed by its own length is broken however much
        // more it changed; without the cap a few stay–travel pairs (mirror mode: a feature
        // travelling past features that stay) outweigh everything else.
        sum += std::min(1.0, (db - da).norm() / std::max(da.norm(), 1.0));
        ++pairs;
      }
    }
    return pairs > 0 ? sum / pairs : 0.0;
  }

  // Fraction of the matched blocks' triangles whose orientation flips from A to B (a
  // reflection, which no fold-free motion reaches: orientation must be kept). Nearly
  // collinear triangles (|sin| of the angle at the first corner < 0.1 in A or B) are skipped.
  double flips() const {
    auto orientation = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
      const Eigen::Vector2d u = q - p, v = r - p;
      const double cross = u.x() * v.y() - u.y() * v.x();
      const double scale = u.norm() * v.norm();
      if (!(scale > 0) || std::abs(cross) < 0.1 * scale) return 0;
      return cross > 0 ? 1 : -1;
    };
    int flipped = 0, triangles = 0;
    for (int i = 0; i < n_; ++i) {
      if (!matched(i)) continue;
      for (int j = i + 1; j < n_; ++j) {
        if (!matched(j)) continue;
        for (int k = j + 1; k < n_; ++k) {
          if (!matched(k)) continue;
          const int oa = orientation(a_[i].position, a_[j].position, a_[k].position);
          const int ob = orientation(target(i), target(j), target(k));
          if (oa == 0 || ob == 0) continue;
          ++triangles;
          if (oa != ob) ++flipped;
        }
      }
    }
    return triangles > 0 ? static_cast<double>(flipped) / triangles : 0.0;
  }

  void visit(int i, double partial) {
    if (partial + rest_[i] >= best_) return;  // every remaining term is ≥ 0
    if (i == n_) {
      const double cost = partial + kStructureWeight * structure() + kOrientationWeight * flips();
      if (cost < best_) {
        best_ = cost;
        best_choice_ = choice_;
      }
      return;
    }
    for (int c = 0; c < static_cast<int>(options_[i].size()); ++c) {
      const Option& op = options_[i][c];
      if (op.b >= 0 && used_[op.b]) continue;
      choice_[i] = c;
      int added = 0;
      if (op.b >= 0) {
        for (int k = 0; k < i; ++k) {
          if (matched(k) && segments_cross(a_[k].position, target(k), a_[i].position, pb_[op.b]))
            ++added;
        }
        used_[op.b] = true;
      }
      visit(i + 1, partial + op.unary + kCrossingPenalty * added);
      if (op.b >= 0) used_[op.b] = false;
    }
  }

  const std::vector<FeatureBlock>& a_;
  const std::vector<Eigen::Vector2d>& pb_;
  std::vector<std::vector<Option>> options_;
  int n_;
  std::vector<double> rest_;
  std::vector<int> choice_, best_choice_;
  std::vector<bool> used_;
  double best_ = std::numeric_limits<double>::infinity();
};

}  // namespace

BlockMatching match_blocks(const std::vector<FeatureBlock>& a, const std::vector<FeatureBlock>& b,
                           const BlockMatchOptions& options) {
  ensure_valid(options);
  BlockMatching result;
  if (a.empty()) return result;

  // Canonical order of B (by position, then the block's own fields, the input index last) so
  // that the result does not depend on the order in which B's candidates are listed.
  std::vector<int> canon(b.size());
  std::iota(canon.begin(), canon.end(), 0);
  std::stable_sort(canon.begin(), canon.end(), [&](int x, int y) {
    const FeatureBlock& p = b[x];
    const FeatureBlock& q = b[y];
    return std::make_tuple(p.position.x(), p.position.y(), p.curvature, p.contour, p.centre,
                           p.first, p.count, p.score) <
           std::make_tuple(q.position.x(), q.position.y(), q.curvature, q.contour, q.centre,
                           q.first, q.count, q.score);
  });
  std::vector<Eigen::Vector2d> pb(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) pb[j] = b[canon[j]].position;

  double diagonal = options.part_diagonal;
  if (!(diagonal > 0)) {
    Eigen::Vector2d lo = a[0].position, hi = a[0].position;
    for (const FeatureBlock& x : a) lo = lo.cwiseMin(x.position), hi = hi.cwiseMax(x.position);
    for (const FeatureBlock& x : b) lo = lo.cwiseMin(x.position), hi = hi.cwiseMax(x.position);
    diagonal = (hi - lo).norm();
    if (!(diagonal > 0)) diagonal = 1.0;
  }

  // Unary terms: appearance (mirror-aware: the smaller of the direct distance and the distance
  // to the mirrored B patch, (−1)^p T_pq) and path length; keep the best few per A block.
  std::vector<std::vector<Option>> per_block(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    std::vector<Option> all;
    for (std::size_t j = 0; j < b.size(); ++j) {
      const FeatureBlock& bj = b[canon[j]];
      Option op;
      op.b = static_cast<int>(j);
      op.appearance = descriptor_distance(a[i].moments, bj.moments, false);
      if (options.mirror_aware) {
        const double m = descriptor_distance(a[i].moments, bj.moments, true);
        if (m < op.appearance) {
          op.appearance = m;
          op.mirrored = true;
        }
      }
      op.unary = kAppearanceWeight * op.appearance +
                 kPathWeight * (bj.position - a[i].position).norm() / diagonal;
      all.push_back(op);
    }
    std::stable_sort(all.begin(), all.end(),
                     [](const Option& x, const Option& y) { return x.unary < y.unary; });
    if (static_cast<int>(all.size()) > kCandidatesPerBlock) all.resize(kCandidatesPerBlock);
    Option none;
    none.unary = kUnmatchedCost;
    all.push_back(none);
    per_block[i] = std::move(all);
  }

  Search search(a, pb, std::move(per_block));
  search.run();
  result.cost = search.best_cost();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Option& op = search.chosen(static_cast<int>(i));
    if (op.b < 0) continue;
    BlockMatch m;
    m.a = static_cast<int>(i);
    m.b = canon[op.b];
    m.mirrored = op.mirrored;
    m.appearance = op.appearance;
    result.matches.push_back(m);
  }
  return result;
}

}  // namespace charanim
