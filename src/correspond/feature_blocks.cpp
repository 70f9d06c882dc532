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
  if (auto p = check_range("patch_size", patch_size, 2, 1024)) return p;
  return first_problem({check_range("keep", keep, 1, 10000),
                        check_range("block_length_px", block_length_px, 1.0, 1e5),
                        check_range("curvature_window_px", curvature_window_px, 0.5, 1e5),
                        check_range("suppression_px", suppression_px, 0.0, 1e6),
                        check_range("moment_order", moment_order, 1, patch_size - 1),
                        check_range("neighbours", neighbours, 1, 1000)});
}

namespace {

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

Eigen::MatrixXd patch_descriptor(const cv::Mat& grey, const Eigen::Vector2d& centre,
                                 const FeatureBlockOptions& options) {
  ensure_valid(options);
  check_grey(grey);
  return describe(grey, centre, TchebichefBasis(options.patch_size, options.moment_order));
}

double descriptor_distance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, bool mirror_b) {
  CHARANIM_ASSERT(a.rows() == b.rows() && a.cols() == b.cols());
  if (!mirror_b) return (a - b).norm();
  return (a - TchebichefBasis::mirrored(b)).norm();
}

std::vector<FeatureBlock> select_feature_blocks(const std::vector<Contour>& contours,
                                                double spacing, const cv::Mat& grey,
                                                const FeatureBlockOptions& options) {
  ensure_valid(options);
  if (!(std::isfinite(spacing) && spacing > 0)) {
    throw Error(ErrorCode::usage, "contour spacing must be a positive number of pixels");
  }
  check_grey(grey);
  const TchebichefBasis basis(options.patch_size, options.moment_order);

  // 1. Candidates: local maxima of |κ| (paper §5.2: "the curvature of the region boundary"),
  //    one per run of block length, in contour order.
  std::vector<FeatureBlock> candidates;
  std::vector<std::pair<std::size_t, std::size_t>> span;  // per contour: [begin, end) in candidates
  const int block_count = std::max(1, static_cast<int>(std::lround(options.block_length_px / spacing)));
  for (std::size_t ci = 0; ci < contours.size(); ++ci) {
    const Contour& c = contours[ci];
    const std::size_t begin = candidates.size();
    const int n = static_cast<int>(c.rows());
    if (n >= 3) {
      const Eigen::VectorXd kappa = turning_curvature(c, options.curvature_window_px);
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
    span.emplace_back(begin, candidates.size());
  }

  // 2. Dissimilarity to neighbours (paper §5.2): the mean descriptor distance to the
  //    `neighbours` nearest candidates on each side along the same contour; a contour's only
  //    candidate is compared with the 2·neighbours nearest candidates (by position) elsewhere.
  for (std::size_t ci = 0; ci < span.size(); ++ci) {
    const auto [begin, end] = span[ci];
    const int m = static_cast<int>(end - begin);
    for (int k = 0; k < m; ++k) {
      FeatureBlock& self = candidates[begin + k];
      std::set<std::size_t> others;
      if (m >= 2) {
        for (int d = 1; d <= options.neighbours; ++d) {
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
        order.resize(std::min<std::size_t>(order.size(), 2 * options.neighbours));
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

  // 3. Best first, then greedy non-maximum suppression by centre distance.
  std::vector<std::size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return candidates[x].score > candidates[y].score;
  });
  std::vector<FeatureBlock> kept;
  const double min_d2 = options.suppression_px * options.suppression_px;
  for (std::size_t idx : order) {
    if (static_cast<int>(kept.size()) >= options.keep) break;
    const FeatureBlock& b = candidates[idx];
    bool free = true;
    for (const FeatureBlock& k : kept)
      if ((k.position - b.position).squaredNorm() < min_d2) free = false;
    if (free) kept.push_back(b);
  }
  return kept;
}

}  // namespace charanim
