#include "charanim/correspond/feature_blocks.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include <opencv2/imgproc.hpp>

#include "charanim/contour/curvature.hpp"
#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/correspond/tchebichef.hpp"

namespace charanim {

std::optional<std::string> FeatureBlockOptions::validate() const {
  return first_problem({check_range("keep", keep, 1, 10000),
                        check_range("block_length_px", block_length_px, 1.0, 1e5),
                        check_range("suppression_px", suppression_px, 0.0, 1e6)});
}

namespace {

// Window of turning_curvature(), pixels: wide enough to ignore the pixel staircase.
constexpr double kCurvatureWindowPx = 8;
// N, the side of the square patch around a block centre (pixels), and the Tchebichef moments up
// to this order in x and y: a patch about a block long, described coarsely enough to match
// across a pose change.
constexpr int kPatchSize = 32;
constexpr int kMomentOrder = 6;
// Dissimilarity is the mean descriptor distance to this many nearest candidates on each side.
constexpr int kNeighbours = 2;

// The descriptor of patch_descriptor() with a basis built once by the caller.
Eigen::MatrixXd describe(const cv::Mat& grey, const Eigen::Vector2d& centre,
                         const TchebichefBasis& basis) {
  const int n = basis.size();
  cv::Mat patch;
  // Bilinear sampling of the N×N square centred at `centre` (pixel-centre coordinates, as in
  // core/image.hpp); OpenCV replicates the border outside the picture.
  cv::getRectSubPix(grey, cv::Size(n, n),
                    cv::Point2f(static_cast<float>(centre.x()), static_cast<float>(centre.y())),
                    patch, CV_32F);
  Eigen::MatrixXd t = basis.moments(patch);
  // t_0 is constant, every other t_p sums to zero: removing the patch mean is T_00 = 0.
  t(0, 0) = 0;
  const double norm = t.norm();  // contrast: unit Frobenius norm
  if (norm > 1e-12) {
    t /= norm;
  } else {
    t.setZero();  // a flat patch has no appearance
  }
  return t;
}

void check_grey(const cv::Mat& grey) {
  CHARANIM_ASSERT(!grey.empty());
  CHARANIM_ASSERT(grey.type() == CV_8UC1 || grey.type() == CV_32FC1);
}

}  // namespace

Eigen::MatrixXd patch_descriptor(const cv::Mat& grey, const Eigen::Vector2d& centre) {
  check_grey(grey);
  return describe(grey, centre, TchebichefBasis(kPatchSize, kMomentOrder));
}

double descriptor_distance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, bool mirror_b) {
  CHARANIM_ASSERT(a.rows() == b.rows() && a.cols() == b.cols());
  if (!mirror_b) return (a - b).norm();
  return (a - TchebichefBasis::mirrored(b)).norm();
}

namespace {

// Candidate blocks of every contour, in contour order, and each contour's range of them.
struct Candidates {
  std::vector<FeatureBlock> blocks;
  std::vector<std::pair<std::size_t, std::size_t>> span;  // per contour: [begin, end) in blocks
};

// Candidates: local maxima of |κ| (paper §5.2: "the curvature of the region boundary"), one per
// run of block length, each described by its patch's moments.
Candidates curvature_extrema(const std::vector<Contour>& contours, double spacing,
                             const cv::Mat& grey, double block_length_px) {
  Candidates out;
  std::vector<FeatureBlock>& candidates = out.blocks;
  const TchebichefBasis basis(kPatchSize, kMomentOrder);
  const int block_count = std::max(1, static_cast<int>(std::lround(block_length_px / spacing)));
  for (std::size_t ci = 0; ci < contours.size(); ++ci) {
    const Contour& c = contours[ci];
    const std::size_t begin = candidates.size();
    const int n = static_cast<int>(c.rows());
    if (n >= 3) {
      const Eigen::VectorXd kappa = turning_curvature(c, kCurvatureWindowPx);
      const int count = std::min(block_count, n);
      const int radius = std::clamp(count / 2, 1, std::max(1, (n - 1) / 2));
      for (int i = 0; i < n; ++i) {
        const double k = std::abs(kappa(i));
        if (!(k > 0)) continue;
        bool extremum = true;
        // Strictly above the samples before, at least the samples after: one sample per plateau.
        for (int d = 1; d <= radius && extremum; ++d) {
          if (std::abs(kappa((i - d + n) % n)) >= k) extremum = false;
          if (std::abs(kappa((i + d) % n)) > k) extremum = false;
        }
        if (!extremum) continue;
        FeatureBlock b;
        b.contour = static_cast<int>(ci);
        b.centre = i;
        b.count = count;
        b.first = ((i - count / 2) % n + n) % n;
        // The extremum between samples: the vertex of the parabola through |κ| at i − 1, i,
        // i + 1 (offset in [−½, ½] sample), so that the position does not snap to the sampling.
        const double km = std::abs(kappa((i - 1 + n) % n)), kp = std::abs(kappa((i + 1) % n));
        const double denom = km - 2 * k + kp;
        const double offset = denom < 0 ? std::clamp(0.5 * (km - kp) / denom, -0.5, 0.5) : 0.0;
        const Eigen::Index side = offset >= 0 ? (i + 1) % n : (i - 1 + n) % n;
        b.position = ((1 - std::abs(offset)) * c.row(i) + std::abs(offset) * c.row(side)).transpose();
        b.curvature = kappa(i);
        b.moments = describe(grey, b.position, basis);
        candidates.push_back(std::move(b));
      }
    }
    out.span.emplace_back(begin, candidates.size());
  }
  return out;
}

// Dissimilarity to neighbours (paper §5.2): the mean descriptor distance to the kNeighbours
// nearest candidates on each side along the same contour; a contour's only candidate is compared
// with the 2·kNeighbours nearest candidates (by position) elsewhere. Sets each score to
// curvature × dissimilarity.
void score_candidates(Candidates& all) {
  std::vector<FeatureBlock>& candidates = all.blocks;
  const auto& span = all.span;
  for (std::size_t ci = 0; ci < span.size(); ++ci) {
    const auto [begin, end] = span[ci];
    const int m = static_cast<int>(end - begin);
    for (int k = 0; k < m; ++k) {
      FeatureBlock& self = candidates[begin + k];
      std::set<std::size_t> others;
      if (m >= 2) {
        for (int d = 1; d <= kNeighbours; ++d) {
          others.insert(begin + (k - d % m + m) % m);
          others.insert(begin + (k + d) % m);
        }
        others.erase(begin + k);
      } else {
        std::vector<std::size_t> order;
        for (std::size_t j = 0; j < candidates.size(); ++j)
          if (j != begin + k) order.push_back(j);
        std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
          return (candidates[x].position - self.position).squaredNorm() <
                 (candidates[y].position - self.position).squaredNorm();
        });
        order.resize(std::min<std::size_t>(order.size(), 2 * kNeighbours));
        others.insert(order.begin(), order.end());
      }
      if (others.empty()) {
        self.dissimilarity = 1.0;  // alone in the picture: nothing to be similar to
      } else {
        double sum = 0;
        for (std::size_t j : others) sum += descriptor_distance(self.moments, candidates[j].moments, false);
        self.dissimilarity = sum / static_cast<double>(others.size());
      }
      self.score = std::abs(self.curvature) * self.dissimilarity;  // curvature × dissimilarity
    }
  }
}

// Best first, then greedy non-maximum suppression by centre distance; at most `keep`.
std::vector<FeatureBlock> best_apart(const std::vector<FeatureBlock>& candidates,
                                     double suppression_px, int keep) {
  std::vector<std::size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return candidates[x].score > candidates[y].score;
  });
  std::vector<FeatureBlock> kept;
  const double min_d2 = suppression_px * suppression_px;
  for (std::size_t idx : order) {
    if (static_cast<int>(kept.size()) >= keep) break;
    const FeatureBlock& b = candidates[idx];
    bool free = true;
    for (const FeatureBlock& k : kept)
      if ((k.position - b.position).squaredNorm() < min_d2) free = false;
    if (free) kept.push_back(b);
  }
  return kept;
}

}  // namespace

std::vector<FeatureBlock> select_feature_blocks(const std::vector<Contour>& contours,
                                                double spacing, const cv::Mat& grey,
                                                const FeatureBlockOptions& options) {
  ensure_valid(options);
  if (!(std::isfinite(spacing) && spacing > 0)) {
    throw Error(ErrorCode::usage, "contour spacing must be a positive number of pixels");
  }
  check_grey(grey);
  Candidates candidates = curvature_extrema(contours, spacing, grey, options.block_length_px);
  score_candidates(candidates);
  return best_apart(candidates.blocks, options.suppression_px, options.keep);
}

}  // namespace charanim
