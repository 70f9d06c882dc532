#include "charanim/correspond/correspondence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/SVD>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/core/sampling.hpp"

namespace charanim {

std::optional<std::string> CorrespondOptions::validate() const {
  return first_problem({check_range("spacing", spacing, 0.5, 100.0), blocks.validate(),
                        check_range("block_weight", block_weight, 0.0, 100.0),
                        check_range("flow_weight", flow_weight, 0.0, 100.0)});
}

const char* to_string(AnchorSource s) {
  switch (s) {
    case AnchorSource::silhouette:
      return "silhouette";
    case AnchorSource::block:
      return "block";
    case AnchorSource::flow:
      return "flow";
    case AnchorSource::ring:
      return "ring";
    case AnchorSource::still:
      return "still";
    case AnchorSource::handle:
      return "handle";
    case AnchorSource::landmark:
      return "landmark";
  }
  return "unknown";
}

namespace {

// Collects anchors with their sources.
struct AnchorList {
  std::vector<Eigen::Vector2d> from, to;
  std::vector<double> weight;
  std::vector<AnchorSource> source;
  void add(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double w, AnchorSource s) {
    from.push_back(a);
    to.push_back(b);
    weight.push_back(w);
    source.push_back(s);
  }
  std::size_t size() const { return from.size(); }
};

Contour clockwise(Contour c) {
  if (c.rows() >= 3 && signed_area2(c) < 0) c = c.colwise().reverse().eval();
  return c;
}

// Rotates a closed contour so that it starts at its point nearest `start`.
Contour start_near(const Contour& c, const Eigen::RowVector2d& start) {
  if (c.rows() == 0) return c;
  Eigen::Index best = 0;
  (c.rowwise() - start).rowwise().squaredNorm().minCoeff(&best);
  Contour out(c.rows(), 2);
  for (Eigen::Index i = 0; i < c.rows(); ++i) out.row(i) = c.row((i + best) % c.rows());
  return out;
}

std::uint8_t at_or_zero(const cv::Mat& m, const Eigen::Vector2d& p) {
  const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
  if (x < 0 || y < 0 || x >= m.cols || y >= m.rows) return 0;
  return m.at<std::uint8_t>(y, x);
}

// Closed boundaries of every labelled region inside `part` (≥ 128), resampled at `spacing`.
std::vector<Contour> region_contours(const cv::Mat& labels, const cv::Mat& part, double spacing,
                                     double min_perimeter, int smoothing) {
  std::vector<Contour> out;
  if (labels.empty()) return out;
  CHARANIM_ASSERT(labels.type() == CV_32SC1 && labels.size() == part.size());
  double lo = 0, hi = 0;
  cv::minMaxLoc(labels, &lo, &hi);
  const cv::Mat inside = part >= 128;
  for (int k = 1; k <= static_cast<int>(hi); ++k) {
    cv::Mat region = (labels == k) & inside;
    if (cv::countNonZero(region) < 16) continue;
    std::vector<std::vector<cv::Point>> found;
    cv::findContours(region, found, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    for (const auto& f : found) {
      Contour c(static_cast<Eigen::Index>(f.size()), 2);
      for (std::size_t i = 0; i < f.size(); ++i)
        c.row(static_cast<Eigen::Index>(i)) << f[i].x, f[i].y;
      const double len = perimeter(c);
      if (len < min_perimeter) continue;
      out.push_back(resample_closed(clockwise(smooth_closed(c, smoothing)),
                                    std::max(8, static_cast<int>(len / spacing))));
    }
  }
  return out;
}

// Mirrors a label map inside the part (nearest; labels cannot be blended).
cv::Mat mirrored_labels(const cv::Mat& labels, const MovingPart& part) {
  if (labels.empty()) return labels;
  cv::Mat out = labels.clone();
  cv::Mat flipped;
  cv::flip(labels(part.box), flipped, 1);
  const cv::Mat inside = part.mask(part.box) >= 128;
  flipped.copyTo(out(part.box), inside);
  return out;
}

// Similarity q ≈ s R(θ) p + t with det > 0 (Umeyama), |θ| ≤ max_rotation, s ∈ [0.8, 1.25].
struct Similarity {
  double s = 1, theta = 0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  Eigen::Vector2d operator()(const Eigen::Vector2d& p) const {
    const double c = std::cos(theta), n = std::sin(theta);
    return s * Eigen::Vector2d(c * p.x() - n * p.y(), n * p.x() + c * p.y()) + t;
  }
};

Similarity fit_similarity(const std::vector<Eigen::Vector2d>& p,
                          const std::vector<Eigen::Vector2d>& q, double max_rotation) {
  Eigen::Vector2d pm = Eigen::Vector2d::Zero(), qm = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    pm += p[i];
    qm += q[i];
  }
  pm /= static_cast<double>(p.size());
  qm /= static_cast<double>(q.size());
  double dot = 0, cross = 0, pp = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d a = p[i] - pm, b = q[i] - qm;
    dot += a.dot(b);
    cross += a.x() * b.y() - a.y() * b.x();
    pp += a.squaredNorm();
  }
  Similarity sim;
  sim.theta = std::clamp(std::atan2(cross, dot), -max_rotation, max_rotation);
  const double c = std::cos(sim.theta), n = std::sin(sim.theta);
  double proj = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d a = p[i] - pm, b = q[i] - qm;
    proj += Eigen::Vector2d(c * a.x() - n * a.y(), n * a.x() + c * a.y()).dot(b);
  }
  sim.s = pp > 0 ? std::clamp(proj / pp, 0.8, 1.25) : 1.0;
  sim.t = Eigen::Vector2d::Zero();
  sim.t = qm - sim(pm);
  return sim;
}

// The samples of a block, in contour order.
std::vector<Eigen::Vector2d> block_samples(const FeatureBlock& b,
                                           const std::vector<Contour>& contours) {
  const Contour& c = contours[static_cast<std::size_t>(b.contour)];
  std::vector<Eigen::Vector2d> out;
  const Eigen::Index n = c.rows();
  for (int k = 0; k < b.count; ++k) out.push_back(c.row(((b.first + k) % n + n) % n).transpose());
  return out;
}

// Resamples a polyline of points to `count` points by index interpolation.
std::vector<Eigen::Vector2d> resample_run(const std::vector<Eigen::Vector2d>& run, int count) {
  std::vector<Eigen::Vector2d> out;
  if (run.empty()) return out;
  for (int k = 0; k < count; ++k) {
    const double u = count > 1 ? static_cast<double>(k) * (run.size() - 1) / (count - 1) : 0.0;
    const std::size_t i = std::min(static_cast<std::size_t>(u), run.size() - 1);
    const std::size_t j = std::min(i + 1, run.size() - 1);
    const double f = u - static_cast<double>(i);
    out.push_back((1 - f) * run[i] + f * run[j]);
  }
  return out;
}

// Feature blocks of `contours` whose centre lies in the part, best first, at most `keep`.
std::vector<FeatureBlock> blocks_in_part(const std::vector<Contour>& contours, double spacing,
                                         const cv::Mat& grey, const cv::Mat& part_mask,
                                         const FeatureBlockOptions& options) {
  FeatureBlockOptions wide = options;
  wide.keep = options.keep * 4;
  std::vector<FeatureBlock> all = select_feature_blocks(contours, spacing, grey, wide);
  std::vector<FeatureBlock> kept;
  for (const FeatureBlock& b : all) {
    if (at_or_zero(part_mask, b.position) < 128) continue;
    kept.push_back(b);
    if (static_cast<int>(kept.size()) == options.keep) break;
  }
  return kept;
}

// Order-preserving alignment of two closed sample lists that start at nearby points (dynamic
// time warping, cost = distance): for each sample of `a`, the index of its partner in `b`. Both
// run in the same direction, so the partners advance monotonically — the direction of travel
// is kept — while each sample pairs with a nearby one: a nearly symmetric silhouette barely
// moves under its mirror, and a protrusion without a twin is stretched or squeezed along.
std::vector<int> dtw_partners(const Contour& a, const Contour& b) {
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(b.rows());
  std::vector<float> cost(static_cast<std::size_t>(n) * m);
  auto at = [&](int i, int j) -> float& { return cost[static_cast<std::size_t>(i) * m + j]; };
  const float inf = std::numeric_limits<float>::infinity();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const float d = static_cast<float>((a.row(i) - b.row(j)).norm());
      float best = (i == 0 && j == 0) ? 0.0f : inf;
      if (i > 0) best = std::min(best, at(i - 1, j));
      if (j > 0) best = std::min(best, at(i, j - 1));
      if (i > 0 && j > 0) best = std::min(best, at(i - 1, j - 1));
      at(i, j) = d + best;
    }
  }
  // Backtrack from (n − 1, m − 1); each sample of a takes the middle of its run of partners.
  std::vector<int> lo(static_cast<std::size_t>(n), m), hi(static_cast<std::size_t>(n), -1);
  int i = n - 1, j = m - 1;
  while (true) {
    lo[static_cast<std::size_t>(i)] = std::min(lo[static_cast<std::size_t>(i)], j);
    hi[static_cast<std::size_t>(i)] = std::max(hi[static_cast<std::size_t>(i)], j);
    if (i == 0 && j == 0) break;
    if (i == 0) {
      --j;
    } else if (j == 0) {
      --i;
    } else {
      const float diag = at(i - 1, j - 1), up = at(i - 1, j), left = at(i, j - 1);
      if (diag <= up && diag <= left) {
        --i;
        --j;
      } else if (up <= left) {
        --i;
      } else {
        --j;
      }
    }
  }
  std::vector<int> partner(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k)
    partner[static_cast<std::size_t>(k)] =
        (lo[static_cast<std::size_t>(k)] + hi[static_cast<std::size_t>(k)]) / 2;
  return partner;
}

// The point of the closed polyline `c` nearest to `q` (projection onto its segments).
Eigen::Vector2d nearest_on_closed(const Contour& c, const Eigen::Vector2d& q) {
  Eigen::Vector2d best = c.row(0).transpose();
  double best_d2 = std::numeric_limits<double>::infinity();
  const Eigen::Index n = c.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d p0 = c.row(i).transpose(), p1 = c.row((i + 1) % n).transpose();
    const Eigen::Vector2d d = p1 - p0;
    const double len2 = d.squaredNorm();
    const double u = len2 > 0 ? std::clamp((q - p0).dot(d) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d p = p0 + u * d;
    const double d2 = (p - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = p;
    }
  }
  return best;
}

// Calls found(i, j) for every pair i < j of the n straight paths from(i) → to(i) that cross
// (proper intersections); a path shorter than 1e-3 px crosses nothing.
template <class From, class To, class Found>
void for_each_crossing(std::size_t n, const From& from, const To& to, const Found& found) {
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a0 = from(i), a1 = to(i);
    if ((a1 - a0).squaredNorm() < 1e-6) continue;
    const Eigen::Vector2d lo_i = a0.cwiseMin(a1), hi_i = a0.cwiseMax(a1);
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector2d b0 = from(j), b1 = to(j);
      const Eigen::Vector2d lo_j = b0.cwiseMin(b1), hi_j = b0.cwiseMax(b1);
      if ((lo_i.array() > hi_j.array()).any() || (lo_j.array() > hi_i.array()).any()) continue;
      if (segments_cross(a0, a1, b0, b1)) found(i, j);
    }
  }
}

// Whether anchor i goes before anchor j when both cross others: landmark anchors only once no
// other anchor crosses anything, then the most crossings, then the least trusted, then the last.
bool drop_before(const AnchorList& list, const std::vector<int>& count, std::size_t i,
                 std::size_t j) {
  const bool landmark_i = list.source[i] == AnchorSource::landmark;
  const bool landmark_j = list.source[j] == AnchorSource::landmark;
  if (landmark_i != landmark_j) return landmark_j;
  return count[i] > count[j] || (count[i] == count[j] && list.weight[i] <= list.weight[j]);
}

// Removes anchors whose paths cross others, the most-crossing first (landmark anchors after all
// others), until none cross.
int remove_crossings(AnchorList& list) {
  const std::size_t n = list.size();
  std::vector<std::vector<int>> crosses(n);
  for_each_crossing(
      n, [&](std::size_t i) { return list.from[i]; }, [&](std::size_t i) { return list.to[i]; },
      [&](std::size_t i, std::size_t j) {
        crosses[i].push_back(static_cast<int>(j));
        crosses[j].push_back(static_cast<int>(i));
      });
  std::vector<int> count(n);
  for (std::size_t i = 0; i < n; ++i) count[i] = static_cast<int>(crosses[i].size());
  std::vector<bool> removed(n, false);
  int dropped = 0;
  while (true) {
    int worst = -1;
    for (std::size_t i = 0; i < n; ++i) {
      if (removed[i] || count[i] == 0) continue;
      if (worst < 0 || drop_before(list, count, i, static_cast<std::size_t>(worst)))
        worst = static_cast<int>(i);
    }
    if (worst < 0) break;
    removed[worst] = true;
    ++dropped;
    for (int j : crosses[worst])
      if (!removed[j]) --count[j];
  }
  AnchorList kept;
  for (std::size_t i = 0; i < n; ++i)
    if (!removed[i]) kept.add(list.from[i], list.to[i], list.weight[i], list.source[i]);
  list = std::move(kept);
  return dropped;
}

// Mirror poses, coarse level of the registration (a pre-alignment A → B that DIS then refines).
// A map x ↦ x + d(x) with its inverse z ↦ z + e(z); both are built fold-free (below), so the
// pre-alignment itself never reverses or folds the part: orientation must be kept.
struct CoarseField {
  cv::Mat forward;  // d: A → B is x ↦ x + d(x), CV_32FC2, A's size
  cv::Mat inverse;  // e: B → A is z ↦ z + e(z)
};

// exp(v) of a grid velocity (node (i, j) at pixel (j·step, i·step)) as a displacement on the
// same grid.
cv::Mat exponential(const cv::Mat& velocity, int step) {
  double largest = 0;  // spectral norm of ∇v, forward differences
  for (int gy = 0; gy + 1 < velocity.rows; ++gy) {
    for (int gx = 0; gx + 1 < velocity.cols; ++gx) {
      const cv::Vec2f c = velocity.at<cv::Vec2f>(gy, gx);
      const cv::Vec2f dx = (velocity.at<cv::Vec2f>(gy, gx + 1) - c) / step;
      const cv::Vec2f dy = (velocity.at<cv::Vec2f>(gy + 1, gx) - c) / step;
      Eigen::Matrix2d j;
      j << dx[0], dy[0], dx[1], dy[1];
      largest = std::max(largest, Eigen::JacobiSVD<Eigen::Matrix2d>(j).singularValues()(0));
    }
  }
  int k = 0;
  while (largest / std::ldexp(1.0, k) > 0.25 && k < 16) ++k;
  cv::Mat u = velocity * (1.0 / std::ldexp(1.0, k));
  for (int i = 0; i < k; ++i) {  // u ← u + u ∘ (x + u): φ ← φ ∘ φ
    cv::Mat next(u.size(), CV_32FC2);
    for (int gy = 0; gy < u.rows; ++gy) {
      for (int gx = 0; gx < u.cols; ++gx) {
        const cv::Vec2f here = u.at<cv::Vec2f>(gy, gx);
        next.at<cv::Vec2f>(gy, gx) =
            here + sample_field(u, gx + here[0] / step, gy + here[1] / step);
      }
    }
    u = next;
  }
  return u;
}

// A grid displacement sampled at every pixel.
cv::Mat upsampled(const cv::Mat& u, int step, cv::Size size) {
  cv::Mat field(size, CV_32FC2);
  for (int y = 0; y < size.height; ++y) {
    cv::Vec2f* row = field.ptr<cv::Vec2f>(y);
    for (int x = 0; x < size.width; ++x) {
      row[x] = sample_field(u, static_cast<float>(x) / step, static_cast<float>(y) / step);
    }
  }
  return field;
}

// A smooth velocity v (A → B) on a grid of step `step`, fitted to the partners `from` → `to` by
// Gaussian kernel regression (Nadaraya–Watson, width `sigma`) — nonparametric regression as in
// the paper (§5), but heavily smoothed: only the large, part-sized moves between A and its
// mirror, far beyond the reach of DIS, are wanted here. Its exponential (scaling and squaring:
// x ↦ x + v/2^k with |∇v|/2^k ≤ ¼ is fold-free, and so is its 2^k-fold composition) is the map:
// where the partners' moves converge (an asymmetric part whose halves trade places under the
// mirror) it squeezes instead of folding, and exp(−v) is its inverse.
// Samples whose weight is below exp(−reach) of the nearest one's are skipped (none by default).
cv::Mat fitted_velocity(const std::vector<Eigen::Vector2d>& from,
                        const std::vector<Eigen::Vector2d>& to, cv::Size size, double sigma,
                        int step, double reach = std::numeric_limits<double>::infinity()) {
  const int gw = (size.width - 1) / step + 2, gh = (size.height - 1) / step + 2;
  cv::Mat velocity(gh, gw, CV_32FC2);
  const double inv2s2 = 1.0 / (2 * sigma * sigma);
  std::vector<double> d2(from.size());
  for (int gy = 0; gy < gh; ++gy) {
    for (int gx = 0; gx < gw; ++gx) {
      const Eigen::Vector2d u(gx * step, gy * step);
      // Weights relative to the nearest sample's, so that they cannot all underflow far away.
      double nearest = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < from.size(); ++i)
        nearest = std::min(nearest, d2[i] = (u - from[i]).squaredNorm());
      double sw = 0;
      Eigen::Vector2d sd = Eigen::Vector2d::Zero();
      for (std::size_t i = 0; i < from.size(); ++i) {
        const double exponent = (d2[i] - nearest) * inv2s2;
        if (exponent > reach) continue;
        const double w = std::exp(-exponent);
        sw += w;
        sd += w * (to[i] - from[i]);
      }
      sd /= sw;
      velocity.at<cv::Vec2f>(gy, gx) =
          cv::Vec2f(static_cast<float>(sd.x()), static_cast<float>(sd.y()));
    }
  }
  return velocity;
}

// Premultiplied luminance (grey × alpha / 255) of a pose, CV_32F, scaled by `scale`.
cv::Mat premultiplied(const cv::Mat& grey, const cv::Mat& alpha, double scale) {
  cv::Mat g, a;
  grey.convertTo(g, CV_32F);
  alpha.convertTo(a, CV_32F, 1.0 / 255);
  cv::Mat p = g.mul(a);
  if (scale < 1) cv::resize(p, p, cv::Size(), scale, scale, cv::INTER_AREA);
  return p;
}

// Makes field.inverse exact to a small fraction of a pixel by a few Newton steps on
// z = y + d(y) from its current guess, so that the forward–backward check on the composed flows
// measures DIS, not the inversion.
void refine_inverse(CoarseField& field) {
  const cv::Size size = field.forward.size();
  const cv::Mat& d = field.forward;
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      cv::Vec2f& e = field.inverse.at<cv::Vec2f>(y, x);
      float py = static_cast<float>(y) + e[1], px = static_cast<float>(x) + e[0];
      for (int it = 0; it < 4; ++it) {
        const cv::Vec2f f = sample_field(d, px, py);
        const float rx = px + f[0] - x, ry = py + f[1] - y;  // φ(p) − z
        if (std::abs(rx) + std::abs(ry) < 1e-3f) break;
        const cv::Vec2f fx = (sample_field(d, px + 1, py) - sample_field(d, px - 1, py)) * 0.5f;
        const cv::Vec2f fy = (sample_field(d, px, py + 1) - sample_field(d, px, py - 1)) * 0.5f;
        const float j00 = 1 + fx[0], j01 = fy[0], j10 = fx[1], j11 = 1 + fy[1];
        const float det = j00 * j11 - j01 * j10;
        if (!(det > 1e-3f)) break;
        px -= (j11 * rx - j01 * ry) / det;
        py -= (-j10 * rx + j00 * ry) / det;
      }
      e = cv::Vec2f(px - static_cast<float>(x), py - static_cast<float>(y));
    }
  }
}

// The coarse field of a full-size forward displacement d, with its inverse: first guess
// e(z) = −d(z − d(z)), then Newton.
CoarseField with_inverse(const cv::Mat& forward) {
  CoarseField field;
  field.forward = forward;
  field.inverse.create(forward.size(), CV_32FC2);
  for (int y = 0; y < forward.rows; ++y)
    for (int x = 0; x < forward.cols; ++x) {
      const cv::Vec2f f = forward.at<cv::Vec2f>(y, x);
      field.inverse.at<cv::Vec2f>(y, x) = -sample_field(forward, x - f[0], y - f[1]);
    }
  refine_inverse(field);
  return field;
}

// The part's inside in a pose, at least `reach` from its edge; within the silhouette's outer
// outline, so that a hole is still inside.
cv::Mat part_inside(const cv::Mat& part_mask, const cv::Mat& alpha, double reach) {
  cv::Mat part = (part_mask >= 128) & filled_silhouette(alpha), padded, depth;
  cv::copyMakeBorder(part, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::distanceTransform(padded, depth, cv::DIST_L2, 3);
  return cv::Mat(depth(cv::Rect(1, 1, alpha.cols, alpha.rows)) >= reach);
}

// The inner detail |p − G_3 ∗ p| of the premultiplied luminance p at `scale`, zero outside
// `inside`.
cv::Mat inner_detail(const cv::Mat& grey, const cv::Mat& alpha, const cv::Mat& inside,
                     double scale) {
  cv::Mat p = premultiplied(grey, alpha, scale), blurred, in;
  cv::GaussianBlur(p, blurred, cv::Size(), 3.0);
  cv::resize(inside, in, p.size(), 0, 0, cv::INTER_NEAREST);
  cv::Mat d = cv::abs(p - blurred), out = cv::Mat::zeros(p.size(), CV_32F);
  d.copyTo(out, in);
  return out;
}

// The move t (in the detail maps' pixels) that maximises Σ_x da(x) · db(x + t) over
// |t_x| ≤ reach_x, |t_y| ≤ reach_y, B's detail zero outside the picture: the correlation of da
// over B padded by the reach (cv::matchTemplate, TM_CCORR). Ties (to float rounding) go to the
// shorter move.
cv::Point best_layout_move(const cv::Mat& da, const cv::Mat& db, int reach_x, int reach_y) {
  cv::Mat padded_b, scores;
  cv::copyMakeBorder(db, padded_b, reach_y, reach_y, reach_x, reach_x, cv::BORDER_CONSTANT,
                     cv::Scalar(0));
  cv::matchTemplate(padded_b, da, scores, cv::TM_CCORR);
  double best_score = -1;
  cv::Point best(0, 0);
  for (int ty = -reach_y; ty <= reach_y; ++ty)
    for (int tx = -reach_x; tx <= reach_x; ++tx) {
      const double score = scores.at<float>(ty + reach_y, tx + reach_x);
      if (score > best_score * (1 + 1e-5) ||
          (score >= best_score * (1 - 1e-5) && std::hypot(tx, ty) < std::hypot(best.x, best.y))) {
        best_score = std::max(best_score, score);
        best = cv::Point(tx, ty);
      }
    }
  return best;
}

// At most about 160 of the silhouette samples, each with its order-preserving partner in the part
// and with itself outside it (where the silhouette stays), appended to `from` → `to`.
void add_silhouette_samples(const MovingPart& part, const Contour& sil_a, const Contour& sil_b,
                            const std::vector<int>& dtw, std::vector<Eigen::Vector2d>& from,
                            std::vector<Eigen::Vector2d>& to) {
  const int n = static_cast<int>(sil_a.rows());
  for (int i = 0; i < n; i += std::max(1, n / 160)) {
    const Eigen::Vector2d a = sil_a.row(i).transpose();
    const bool still = part.kind != "whole" && at_or_zero(part.mask, a) == 0;
    from.push_back(a);
    const Eigen::Vector2d partner = sil_b.row(dtw[static_cast<std::size_t>(i)]).transpose();
    to.push_back(still ? a : partner);
  }
}

// The smooth fold-free map through the partners `from` → `to` (fitted_velocity, then its
// exponential), as a full-size displacement of a picture of `size`.
cv::Mat fold_free_map(const std::vector<Eigen::Vector2d>& from,
                      const std::vector<Eigen::Vector2d>& to, cv::Size size, double sigma) {
  const int step = std::max(2, static_cast<int>(sigma / 4));
  return upsampled(exponential(fitted_velocity(from, to, size, sigma, step), step), step, size);
}

// Kernel weights below exp(−20) of the nearest sample's move no float of the fit.
constexpr double kKernelReach = 20;

// The smooth fold-free map exp(v) nearest to passing through the partners `from` → `to`: v is
// fitted to them (fitted_velocity), then, `rounds` times, v += the fit of what exp(v) still
// misses at the partners (each round a kernel smoothing of the residuals, so that v tends to
// the interpolant the smoothing alone cannot reach); a full-size displacement of `size`.
cv::Mat fold_free_interpolant(const std::vector<Eigen::Vector2d>& from,
                              const std::vector<Eigen::Vector2d>& to, cv::Size size, double sigma,
                              int rounds) {
  const int step = std::max(2, static_cast<int>(sigma / 4));
  cv::Mat velocity = fitted_velocity(from, to, size, sigma, step, kKernelReach);
  cv::Mat map = exponential(velocity, step);
  std::vector<Eigen::Vector2d> residual_to(from.size());
  for (int round = 0; round < rounds; ++round) {
    for (std::size_t i = 0; i < from.size(); ++i) {
      const cv::Vec2f u = sample_field(map, static_cast<float>(from[i].x() / step),
                                       static_cast<float>(from[i].y() / step));
      residual_to[i] = to[i] - Eigen::Vector2d(u[0], u[1]);
    }
    velocity += fitted_velocity(from, residual_to, size, sigma, step, kKernelReach);
    map = exponential(velocity, step);
  }
  return upsampled(map, step, size);
}

// The smooth fold-free map that holds the silhouette samples (in the part) on their partners and
// moves a grid over `inner_a` by t, as a full-size displacement.
cv::Mat layout_shift_map(const KeyPoses& poses, const Contour& sil_a, const Contour& sil_b,
                         const std::vector<int>& dtw, const cv::Mat& inner_a,
                         const Eigen::Vector2d& t, double sigma) {
  const cv::Rect box = poses.part.box;
  std::vector<Eigen::Vector2d> from, to;
  add_silhouette_samples(poses.part, sil_a, sil_b, dtw, from, to);
  const int grid = std::max(4, std::max(box.width, box.height) / 16);
  for (int y = box.y + grid / 2; y < box.y + box.height; y += grid)
    for (int x = box.x + grid / 2; x < box.x + box.width; x += grid)
      if (inner_a.at<std::uint8_t>(y, x)) {
        from.emplace_back(x, y);
        to.push_back(from.back() + t);
      }
  return fold_free_map(from, to, inner_a.size(), sigma);
}

// Mirror poses, a pre-alignment for features that slide across the part under the mirror: a
// face turned to one side has, in its mirror, its eyes, nose and mouth where the other side's
// were, while the outline of the head hardly changes, so the twin of each feature is on the
// wrong side (pairing them folds the field) and the nearest look-alike is the wrong feature.
// The layout of the inside as a whole is what moves: the translation t that best lays B's inner
// detail on A's (over the part's inside at least `margin` from its edge, at most 160 px across),
// searched over horizontal moves up to half the part's width and small vertical ones. The map
// moves that inside by t and holds the silhouette on its order-preserving partners, fitted as a
// smooth fold-free map (where the two disagree it squeezes instead of folding). Empty when the
// best t is no move.
cv::Mat interior_shift(const KeyPoses& poses, const cv::Mat& grey_a, const cv::Mat& grey_b,
                       const Contour& sil_a, const Contour& sil_b, const std::vector<int>& dtw,
                       double sigma, double margin) {
  const cv::Rect box = poses.part.box;
  const double scale = std::min(1.0, 160.0 / std::max(box.width, box.height));
  const cv::Mat inner_a = part_inside(poses.part.mask, poses.a.alpha, margin);
  const cv::Mat da = inner_detail(grey_a, poses.a.alpha, inner_a, scale);
  const cv::Mat db = inner_detail(grey_b, poses.b.alpha,
                                  part_inside(poses.part.mask, poses.b.alpha, margin), scale);
  if (cv::countNonZero(da) == 0 || cv::countNonZero(db) == 0) return {};
  const cv::Point best = best_layout_move(da, db, static_cast<int>(0.5 * box.width * scale),
                                          static_cast<int>(0.1 * box.height * scale));
  const Eigen::Vector2d t(best.x / scale, best.y / scale);
  if (t.norm() < 2) return {};
  return layout_shift_map(poses, sil_a, sil_b, dtw, inner_a, t, sigma);
}

// p + F(p) when the forward flow F and the backward flow G agree there (|F(p) + G(p + F(p))| ≤
// `tolerance`).
std::optional<Eigen::Vector2d> consistent_target(const cv::Mat& ab, const cv::Mat& ba,
                                                 const Eigen::Vector2d& p, double tolerance) {
  const cv::Vec2f f = sample_field(ab, static_cast<float>(p.x()), static_cast<float>(p.y()));
  const Eigen::Vector2d q = p + Eigen::Vector2d(f[0], f[1]);
  const cv::Vec2f g = sample_field(ba, static_cast<float>(q.x()), static_cast<float>(q.y()));
  if (std::hypot(f[0] + g[0], f[1] + g[1]) > tolerance) return std::nullopt;
  return q;
}

// How well the flow F overlays B on A over `where` (every 4th row and column): mean
// |A(p) − B(p + F(p))| of the grey levels, the ghosting (METRICS.md) its anchors would leave.
double flow_overlay_error(const cv::Mat& grey_a, const cv::Mat& grey_b, const cv::Mat& ab,
                          const cv::Mat& where) {
  double sum = 0;
  int n = 0;
  for (int y = 0; y < where.rows; y += 4) {
    for (int x = 0; x < where.cols; x += 4) {
      if (!where.at<std::uint8_t>(y, x)) continue;
      const cv::Vec2f f = ab.at<cv::Vec2f>(y, x);
      const float v = sample_grey(grey_b, static_cast<float>(x) + f[0], static_cast<float>(y) + f[1]);
      sum += std::abs(grey_a.at<std::uint8_t>(y, x) - v);
      ++n;
    }
  }
  return n ? sum / n : 0.0;
}

// Dense registration A → B and (when `ba` is given) B → A by DIS (preset MEDIUM). With a coarse
// displacement `coarse` (A → B, may be empty), coarse to fine: B is first pulled back onto A's
// frame, B'(x) = B(x + c(x)), DIS registers A with B' (a small residual r, and s for B' → A),
// and the results are composed into A → B: F(x) = r(x) + c(x + r(x)), and B → A: for
// z = y + c(y), G(z) = y + s(y) − z. F(p) + G(p + F(p)) = r(p) + s(p + r(p)), so the
// forward–backward check on the composed flows is the one on the residuals.
void dense_registration(const cv::Mat& grey_a, const cv::Mat& grey_b, const CoarseField& pre,
                        cv::Mat* ab, cv::Mat* ba) {
  const cv::Mat& coarse = pre.forward;
  cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  if (coarse.empty()) {
    dis->calc(grey_a, grey_b, *ab);
    if (ba) dis->calc(grey_b, grey_a, *ba);
    return;
  }
  const cv::Size size = grey_a.size();
  cv::Mat map(size, CV_32FC2);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      map.at<cv::Vec2f>(y, x) =
          cv::Vec2f(static_cast<float>(x), static_cast<float>(y)) + coarse.at<cv::Vec2f>(y, x);
  cv::Mat aligned_b, r, s;
  cv::remap(grey_b, aligned_b, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  dis->calc(grey_a, aligned_b, r);  // fresh outputs: DIS starts from zero on the residual
  if (ba) dis->calc(aligned_b, grey_a, s);
  const cv::Mat& inverse = pre.inverse;
  ab->create(size, CV_32FC2);
  if (ba) ba->create(size, CV_32FC2);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const cv::Vec2f rf = r.at<cv::Vec2f>(y, x);
      ab->at<cv::Vec2f>(y, x) = rf + sample_field(coarse, x + rf[0], y + rf[1]);
      if (!ba) continue;
      const cv::Vec2f e = inverse.at<cv::Vec2f>(y, x);  // y_pre = z + e(z)
      const cv::Vec2f sf = sample_field(s, x + e[0], y + e[1]);
      ba->at<cv::Vec2f>(y, x) = e + sf;
    }
  }
}

}  // namespace

long long count_crossing_paths(const Anchors& anchors) {
  long long crossings = 0;
  const auto row = [](const Eigen::MatrixX2d& m) {
    return [&m](std::size_t i) -> Eigen::Vector2d {
      return m.row(static_cast<Eigen::Index>(i)).transpose();
    };
  };
  for_each_crossing(static_cast<std::size_t>(anchors.size()), row(anchors.from), row(anchors.to),
                    [&](std::size_t, std::size_t) { ++crossings; });
  return crossings;
}

namespace {

// Silhouette sampling: at least this many samples, so that a small character keeps its shape …
constexpr int kMinSilhouetteSamples = 64;
// … and at most this many, which bounds the O(n²) alignment and crossing search.
constexpr int kMaxSilhouetteSamples = 1200;
// Moving-average radius on traced contours: removes the pixel staircase, keeps the corners.
constexpr int kContourSmoothing = 2;
// Region boundaries shorter than this (pixels) are specks, not features.
constexpr double kMinRegionPerimeter = 40;
// Largest |rotation| of a block's carrying similarity, radians: a block turned further is a
// mismatch, not a motion.
constexpr double kMaxBlockRotation = 0.5;
// Grid step of flow anchors, pixels: dense enough for LOESS to keep detail, few enough to fit.
constexpr int kFlowStep = 8;
// Forward–backward disagreement of the flow allowed by the check, pixels.
constexpr double kFlowConsistencyPx = 1.0;
// No flow anchor within this × block length of a moved block (they would pull it back).
constexpr double kFlowBlockClearance = 1.5;
// Smoothing width of the interior shift's map, × the part's larger side: part-sized moves only.
constexpr double kInteriorShiftSigma = 0.12;
// The inside the interior shift compares keeps this far from the part's edge, × its larger side.
constexpr double kInteriorMargin = 0.1;
// Identity ring: its distance outside the character (× the part's larger side), the arc length
// between its samples (pixels) and their confidence; far enough not to hold the motion back.
constexpr double kRingDistance = 0.12;
constexpr double kRingSpacing = 12.0;
constexpr double kRingWeight = 0.5;
// Identity anchors on the character outside the part: grid step (pixels) and confidence.
constexpr int kStillSpacing = 16;
constexpr double kStillWeight = 0.5;
// Confidence of landmark anchors, well above the blocks' and the silhouette's: a landmark is a
// named point of the face, not a match of appearance.
constexpr double kLandmarkWeight = 8.0;
// Smoothing width of the landmark field, × the interocular distance: the face's layout moves as
// a whole, not each feature on its own.
constexpr double kLandmarkFieldSigma = 0.35;
// The landmark field ignores the silhouette's partners nearer than this × the interocular
// distance to a landmark: where a turned face's outline runs by its features, the features lead.
constexpr double kLandmarkClearance = 0.5;
// Rounds of residual fitting that bring the landmark field close to its partners.
constexpr int kLandmarkFieldRounds = 4;
// The flow inside the face and the feature blocks must agree with the landmark field within
// this × the interocular distance.
constexpr double kLandmarkAgreement = 0.2;
// Outside the face the landmark field is an extrapolation: under the mirror the flow there (hair,
// headwear) must agree with it within this many times the face's tolerance.
constexpr double kOutsideFaceAgreement = 2.0;

// The two silhouettes, sampled alike, and the pairing of their samples.
struct Silhouettes {
  Contour a, b;
  std::vector<int> partner;  // for each sample of a, the index of its partner in b
  int count() const { return static_cast<int>(a.rows()); }
};

// The silhouettes, clockwise, evenly resampled, B started near A's start so that the alignment
// is a small shift.
Silhouettes trace_silhouettes(const KeyPoses& poses, double spacing) {
  const Contour traced_a = trace_outer_contour(poses.a.alpha);
  const Contour traced_b = trace_outer_contour(poses.b.alpha);
  if (traced_a.rows() < 3 || traced_b.rows() < 3) {
    throw Error(ErrorCode::nothing_to_animate, "the character's silhouette is too small to move");
  }
  const int count = std::clamp(static_cast<int>(perimeter(traced_a) / spacing),
                               kMinSilhouetteSamples, kMaxSilhouetteSamples);
  Silhouettes s;
  s.a = resample_closed(clockwise(smooth_closed(traced_a, kContourSmoothing)), count);
  s.b = resample_closed(
      start_near(clockwise(smooth_closed(traced_b, kContourSmoothing)), s.a.row(0)), count);
  return s;
}

// Mirror poses: order-preserving nearest alignment (B started at the sample nearest A's start).
// Two pictures: the best cyclic shift (then refined along the flow, add_silhouette_anchors).
std::vector<int> silhouette_partners(const Contour& sil_a, const Contour& sil_b, bool mirror) {
  const int count = static_cast<int>(sil_a.rows());
  std::vector<int> partner(static_cast<std::size_t>(count));
  if (mirror) {
    Eigen::Index nearest = 0;
    (sil_b.rowwise() - sil_a.row(0)).rowwise().squaredNorm().minCoeff(&nearest);
    Contour b_from_nearest(count, 2);
    for (int k = 0; k < count; ++k) b_from_nearest.row(k) = sil_b.row((k + nearest) % count);
    const std::vector<int> p = dtw_partners(sil_a, b_from_nearest);
    for (int k = 0; k < count; ++k)
      partner[static_cast<std::size_t>(k)] =
          static_cast<int>((p[static_cast<std::size_t>(k)] + nearest) % count);
  } else {
    const int shift = best_cyclic_shift(sil_a, sil_b);
    for (int k = 0; k < count; ++k) partner[static_cast<std::size_t>(k)] = (k + shift) % count;
  }
  return partner;
}

// Both poses' faces: landmark k of A paired with landmark k of B.
struct FacePairs {
  std::vector<Eigen::Vector2d> a, b;  // the pairs whose two points lie in the picture
  double interocular = 0;             // A's, between the eyes' centres, pixels
  cv::Mat region;                     // A's face: the landmarks' convex hull, CV_8UC1
};

Eigen::Vector2d mean_of(const FaceLandmarks& p, int first, int last) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int k = first; k <= last; ++k) sum += p[static_cast<std::size_t>(k)];
  return sum / (last - first + 1);
}

// The landmark pairs of two poses that both carry a face; nothing without two faces, with fewer
// than three pairs in the picture, or with eyes less than two pixels apart.
std::optional<FacePairs> face_pairs(const KeyPoses& poses) {
  if (!poses.face_a || !poses.face_b) return std::nullopt;
  const cv::Size size = poses.a.alpha.size();
  const auto in_picture = [&size](const Eigen::Vector2d& p) {
    return p.allFinite() && p.x() >= 0 && p.y() >= 0 && p.x() <= size.width - 1 &&
           p.y() <= size.height - 1;
  };
  FacePairs face;
  std::vector<cv::Point> points;
  for (int k = 0; k < kFaceLandmarks; ++k) {
    const Eigen::Vector2d& a = poses.face_a->landmarks[static_cast<std::size_t>(k)];
    const Eigen::Vector2d& b = poses.face_b->landmarks[static_cast<std::size_t>(k)];
    if (!in_picture(a) || !in_picture(b)) continue;
    face.a.push_back(a);
    face.b.push_back(b);
    points.emplace_back(static_cast<int>(std::lround(a.x())), static_cast<int>(std::lround(a.y())));
  }
  const FaceLandmarks& la = poses.face_a->landmarks;
  face.interocular = (mean_of(la, 42, 47) - mean_of(la, 36, 41)).norm();
  if (face.a.size() < 3 || !(face.interocular >= 2)) return std::nullopt;
  std::vector<cv::Point> hull;
  cv::convexHull(points, hull);
  face.region = cv::Mat::zeros(size, CV_8UC1);
  cv::fillConvexPoly(face.region, hull, cv::Scalar(255));
  return face;
}

// The landmark field: the smooth fold-free map A → B through the landmark pairs and, for mirror
// poses, the silhouette's partners (the outline holds while the features slide across the face
// as one layout), as a full-size displacement.
cv::Mat landmark_field(const KeyPoses& poses, const Silhouettes& sil, const FacePairs& face) {
  std::vector<Eigen::Vector2d> from = face.a, to = face.b;
  if (poses.kind == KeyPoseKind::mirror) {
    std::vector<Eigen::Vector2d> sil_from, sil_to;
    add_silhouette_samples(poses.part, sil.a, sil.b, sil.partner, sil_from, sil_to);
    const double clearance = kLandmarkClearance * face.interocular;
    for (std::size_t i = 0; i < sil_from.size(); ++i) {
      bool near = false;
      for (const Eigen::Vector2d& a : face.a) near = near || (a - sil_from[i]).norm() < clearance;
      if (near) continue;
      from.push_back(sil_from[i]);
      to.push_back(sil_to[i]);
    }
  }
  return fold_free_interpolant(from, to, poses.a.alpha.size(),
                               std::max(2.0, kLandmarkFieldSigma * face.interocular),
                               kLandmarkFieldRounds);
}

// Region boundaries inside the moving part, after each pose's silhouette. Mirror poses: B's
// labels are A's, mirrored.
void add_region_contours(const KeyPoses& poses, const cv::Mat& regions_a, const cv::Mat& regions_b,
                         double spacing, Correspondence& result) {
  const bool mirror = poses.kind == KeyPoseKind::mirror;
  const cv::Mat labels_b = mirror ? mirrored_labels(regions_a, poses.part) : regions_b;
  for (Contour& c : region_contours(regions_a, poses.part.mask, spacing, kMinRegionPerimeter,
                                    kContourSmoothing)) {
    result.contours_a.push_back(std::move(c));
  }
  for (Contour& c : region_contours(labels_b, poses.part.mask, spacing, kMinRegionPerimeter,
                                    kContourSmoothing)) {
    result.contours_b.push_back(std::move(c));
  }
}

// Feature blocks of both poses and their matching under spatial structure (mirror-aware for
// mirror poses, path lengths measured against the part's diagonal).
void match_feature_blocks(const KeyPoses& poses, const cv::Mat& grey_a, const cv::Mat& grey_b,
                          double spacing, const FeatureBlockOptions& blocks,
                          Correspondence& result) {
  result.blocks_a = blocks_in_part(result.contours_a, spacing, grey_a, poses.part.mask, blocks);
  result.blocks_b = blocks_in_part(result.contours_b, spacing, grey_b, poses.part.mask, blocks);
  BlockMatchOptions matching;
  matching.mirror_aware = poses.kind == KeyPoseKind::mirror;
  matching.part_diagonal = std::hypot(poses.part.box.width, poses.part.box.height);
  if (!result.blocks_a.empty() && !result.blocks_b.empty()) {
    result.matching = match_blocks(result.blocks_a, result.blocks_b, matching);
  }
}

// The dense registration of A with B, as the anchors use it.
struct Registration {
  cv::Mat ab, ba;           // flow A → B, and B → A for the check; empty without flow
  bool mirror = false;      // the poses are A and its mirror
  bool check = false;       // only where the forward and backward flows agree
  bool prealigned = false;  // the flow refines a pre-alignment (the landmarks' or the shift's)
  cv::Mat inner;            // the character eroded: pixels whose flow is the character's own
  cv::Mat landmark;         // the landmark field A → B (a displacement); empty without faces
  cv::Mat face;             // A's face, where the flow must agree with the landmark field
  double agreement = 0;     // how closely, pixels
};

// DIS, forward and (for the check) backward. Mirror poses with faces: DIS refines the landmark
// field. Mirror poses with a moving part and no landmarks: the interior shift's pre-aligned
// registration replaces DIS alone when it overlays B on A better over the character. The check
// is for two pictures only: under the mirror, features that trade places make DIS forward and
// backward settle on different matches, each of which still overlays B on A well.
Registration register_poses(const KeyPoses& poses, const cv::Mat& grey_a, const cv::Mat& grey_b,
                            const Silhouettes& sil, const std::optional<FacePairs>& face,
                            const CorrespondOptions& options) {
  Registration reg;
  cv::erode(poses.a.alpha >= 128, reg.inner,
            cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  const bool mirror = poses.kind == KeyPoseKind::mirror;
  reg.mirror = mirror;
  reg.check = !mirror && options.flow_check;
  if (face) {
    reg.landmark = landmark_field(poses, sil, *face);
    reg.face = face->region;
    reg.agreement = kLandmarkAgreement * face->interocular;
  }
  if (!options.use_flow) return reg;
  cv::Mat* backward = reg.check ? &reg.ba : nullptr;
  if (mirror && face) {
    dense_registration(grey_a, grey_b, with_inverse(reg.landmark), &reg.ab, backward);
    reg.prealigned = true;
    return reg;
  }
  dense_registration(grey_a, grey_b, CoarseField{}, &reg.ab, backward);
  if (!mirror || !options.mirror_interior_shift || poses.part.kind == "whole" ||
      poses.part.detector == PartDetector::cascade || poses.part.detector == PartDetector::dlib)
    return reg;
  const int side = std::max(poses.part.box.width, poses.part.box.height);
  const cv::Mat shift = interior_shift(poses, grey_a, grey_b, sil.a, sil.b, sil.partner,
                                       std::max(2.0, kInteriorShiftSigma * side),
                                       kInteriorMargin * side);
  if (shift.empty()) return reg;
  cv::Mat pre_ab, pre_ba;
  dense_registration(grey_a, grey_b, with_inverse(shift), &pre_ab, backward ? &pre_ba : nullptr);
  if (flow_overlay_error(grey_a, grey_b, pre_ab, reg.inner) <
      flow_overlay_error(grey_a, grey_b, reg.ab, reg.inner)) {
    reg.ab = pre_ab;
    reg.ba = pre_ba;
    reg.prealigned = true;
  }
  return reg;
}

// What the block anchors leave to the others.
struct BlockCover {
  std::vector<bool> covered;                              // silhouette samples in matched blocks
  std::vector<std::pair<Eigen::Vector2d, double>> moved;  // (A position, clearance) of moved blocks
};

// Whether a block that `sim` carries agrees with the layout the registration has carried as a
// whole (large, smooth moves that DIS alone cannot make): mirror poses with faces, the landmark
// field; after the interior shift, the pre-aligned flow. A block that the appearance matching
// pairs elsewhere (most often with its own mirrored twin, on the far side of that layout) does
// not.
bool block_agrees(const Registration& reg, const FeatureBlock& block, const Similarity& sim,
                  double block_length) {
  const bool landmarks = reg.mirror && !reg.landmark.empty();
  if (!landmarks && !reg.prealigned) return true;
  const cv::Mat& layout = landmarks ? reg.landmark : reg.ab;
  const double tolerance = landmarks ? reg.agreement : 0.5 * block_length;
  const cv::Vec2f f = sample_field(layout, static_cast<float>(block.position.x()),
                                   static_cast<float>(block.position.y()));
  return (sim(block.position) - block.position - Eigen::Vector2d(f[0], f[1])).norm() <= tolerance;
}

// Block anchors: each matched block's samples carried by an orientation-preserving similarity.
BlockCover add_block_anchors(const Correspondence& result, const Registration& reg, int count,
                             const CorrespondOptions& options, AnchorList& list) {
  BlockCover cover;
  cover.covered.assign(static_cast<std::size_t>(count), false);
  const double block_length = options.blocks.block_length_px;
  for (const BlockMatch& m : result.matching.matches) {
    const FeatureBlock& ba = result.blocks_a[static_cast<std::size_t>(m.a)];
    const FeatureBlock& bb = result.blocks_b[static_cast<std::size_t>(m.b)];
    const std::vector<Eigen::Vector2d> pa = block_samples(ba, result.contours_a);
    std::vector<Eigen::Vector2d> pb =
        resample_run(block_samples(bb, result.contours_b), static_cast<int>(pa.size()));
    if (pa.size() < 2 || pb.size() != pa.size()) continue;
    const Similarity sim = fit_similarity(pa, pb, kMaxBlockRotation);
    if (!block_agrees(reg, ba, sim, block_length)) continue;
    for (const Eigen::Vector2d& p : pa)
      list.add(p, sim(p), options.block_weight, AnchorSource::block);
    if (ba.contour == 0) {
      for (int k = 0; k < ba.count; ++k)
        cover.covered[static_cast<std::size_t>(((ba.first + k) % count + count) % count)] = true;
    }
    // A moved block keeps DIS's flow anchors at a distance (they would pull its samples back);
    // a pre-aligned registration agrees with every block still kept, and its flow anchors hold
    // the skin around a moved feature, which else only the silhouette would.
    if (!reg.prealigned && (sim(ba.position) - ba.position).norm() > 2.0) {
      cover.moved.emplace_back(ba.position, kFlowBlockClearance * block_length);
    }
  }
  return cover;
}

// p + F(p), or nothing where the check finds that the forward and backward flows disagree.
std::optional<Eigen::Vector2d> flow_target(const Registration& reg, const Eigen::Vector2d& p) {
  if (reg.ab.empty()) return std::nullopt;
  if (!reg.check) {
    const cv::Vec2f f = sample_field(reg.ab, static_cast<float>(p.x()), static_cast<float>(p.y()));
    return p + Eigen::Vector2d(f[0], f[1]);
  }
  return consistent_target(reg.ab, reg.ba, p, kFlowConsistencyPx);
}

// The median flow of the pixels well inside the character within 8 px of `a` (every second row
// and column); nothing where fewer than three have one.
std::optional<Eigen::Vector2d> inner_flow_near(const Registration& reg, const Eigen::Vector2d& a) {
  if (reg.ab.empty()) return std::nullopt;
  const cv::Size size = reg.inner.size();
  std::vector<double> dx, dy;
  const int r = 8, cx = static_cast<int>(std::lround(a.x())),
            cy = static_cast<int>(std::lround(a.y()));
  for (int y = std::max(0, cy - r); y <= std::min(size.height - 1, cy + r); y += 2) {
    for (int x = std::max(0, cx - r); x <= std::min(size.width - 1, cx + r); x += 2) {
      if (!reg.inner.at<std::uint8_t>(y, x)) continue;
      if (const auto q = flow_target(reg, Eigen::Vector2d(x, y))) {
        dx.push_back(q->x() - x);
        dy.push_back(q->y() - y);
      }
    }
  }
  if (dx.size() < 3) return std::nullopt;
  std::nth_element(dx.begin(), dx.begin() + dx.size() / 2, dx.end());
  std::nth_element(dy.begin(), dy.begin() + dy.size() / 2, dy.end());
  return Eigen::Vector2d(dx[dx.size() / 2], dy[dy.size() / 2]);
}

// Silhouette anchors (the samples that no matched block already carries).
void add_silhouette_anchors(const KeyPoses& poses, const Silhouettes& sil, const Registration& reg,
                            const std::vector<bool>& covered, double spacing, AnchorList& list) {
  const bool mirror = poses.kind == KeyPoseKind::mirror;
  for (int i = 0; i < sil.count(); ++i) {
    if (covered[static_cast<std::size_t>(i)]) continue;
    const Eigen::Vector2d a = sil.a.row(i).transpose();
    Eigen::Vector2d b = sil.b.row(sil.partner[static_cast<std::size_t>(i)]).transpose();
    if (mirror && poses.part.kind != "whole" && at_or_zero(poses.part.mask, a) == 0) {
      b = a;  // outside the moving part the silhouette stays
    } else if (!reg.ab.empty()) {
      // The flow at the silhouette mixes the character's motion with the background's, so take
      // the median consistent flow of nearby pixels well inside the character, then snap to B's
      // silhouette. In mirror mode too: the registration pairs the silhouette side to side,
      // where an arc-length alignment of a silhouette with its mirror pairs it across.
      // Where the flow cannot be trusted, the sample is left out: arc-length alignment of two
      // differently bent silhouettes is off by several pixels, worse than no anchor.
      const auto f = inner_flow_near(reg, a);
      if (!f) continue;
      const Eigen::Vector2d q = a + *f;
      const Eigen::Vector2d snapped = nearest_on_closed(sil.b, q);
      if ((snapped - q).squaredNorm() > 4 * spacing * spacing) continue;
      b = snapped;
    }
    list.add(a, b, 1.0, AnchorSource::silhouette);
  }
}

// Whether the flow anchor p → q agrees with the landmark field: inside the face within the
// agreement, outside it within kOutsideFaceAgreement times that under the mirror (where the
// flow between a head and its mirror pairs unlike hair), always outside it for two pictures.
bool agrees_with_landmarks(const Registration& reg, const Eigen::Vector2d& p,
                           const Eigen::Vector2d& q) {
  if (reg.landmark.empty()) return true;
  const bool inside = at_or_zero(reg.face, p) != 0;
  if (!inside && !reg.mirror) return true;
  const cv::Vec2f c = sample_field(reg.landmark, static_cast<float>(p.x()), static_cast<float>(p.y()));
  return (q - p - Eigen::Vector2d(c[0], c[1])).norm() <= (inside ? 1.0 : kOutsideFaceAgreement) * reg.agreement;
}

// Flow anchors on a grid inside the character and the part, away from moved blocks and, in the
// face, where they agree with the landmark field; returns the number of grid points tried.
int add_flow_anchors(const KeyPoses& poses, const Registration& reg,
                     const std::vector<std::pair<Eigen::Vector2d, double>>& moved_blocks,
                     double weight, AnchorList& list) {
  const cv::Size size = poses.a.alpha.size();
  int candidates = 0;
  for (int y = kFlowStep / 2; y < size.height; y += kFlowStep) {
    for (int x = kFlowStep / 2; x < size.width; x += kFlowStep) {
      if (!reg.inner.at<std::uint8_t>(y, x) || poses.part.mask.at<std::uint8_t>(y, x) < 128)
        continue;
      ++candidates;
      const Eigen::Vector2d p(x, y);
      bool near_moved = false;
      for (const auto& [c, r] : moved_blocks) near_moved = near_moved || (p - c).norm() < r;
      if (near_moved) continue;
      const auto q = flow_target(reg, p);
      if (!q || at_or_zero(poses.b.alpha, *q) < 128 || !agrees_with_landmarks(reg, p, *q))
        continue;
      list.add(p, *q, weight, AnchorSource::flow);
    }
  }
  return candidates;
}

// Landmark anchors: landmark k of A → landmark k of B, also where A's matte does not reach (the
// face is on the character).
void add_landmark_anchors(const std::optional<FacePairs>& face, AnchorList& list) {
  if (!face) return;
  for (std::size_t k = 0; k < face->a.size(); ++k)
    list.add(face->a[k], face->b[k], kLandmarkWeight, AnchorSource::landmark);
}

// Identity anchors on a ring around both silhouettes.
void add_ring_anchors(const KeyPoses& poses, AnchorList& list) {
  const int margin = std::max(
      3, static_cast<int>(std::lround(kRingDistance *
                                      std::max(poses.part.box.width, poses.part.box.height))));
  cv::Mat both = cv::max(poses.a.alpha, poses.b.alpha) >= 128;
  cv::Mat padded;
  cv::copyMakeBorder(both, padded, margin + 1, margin + 1, margin + 1, margin + 1,
                     cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::dilate(padded, padded,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * margin + 1, 2 * margin + 1}));
  Contour ring = trace_outer_contour(padded);
  if (ring.rows() < 3) return;
  ring = resample_closed(ring, std::max(16, static_cast<int>(perimeter(ring) / kRingSpacing)));
  ring.array() -= margin + 1;
  for (Eigen::Index i = 0; i < ring.rows(); ++i) {
    list.add(ring.row(i).transpose(), ring.row(i).transpose(), kRingWeight, AnchorSource::ring);
  }
}

// Identity anchors on the character outside the moving part.
void add_still_anchors(const KeyPoses& poses, AnchorList& list) {
  const cv::Size size = poses.a.alpha.size();
  cv::Mat outside;
  cv::dilate(poses.part.mask > 0, outside, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
  outside = (poses.a.alpha >= 128) & ~outside;
  for (int y = kStillSpacing / 2; y < size.height; y += kStillSpacing)
    for (int x = kStillSpacing / 2; x < size.width; x += kStillSpacing)
      if (outside.at<std::uint8_t>(y, x)) {
        list.add(Eigen::Vector2d(x, y), Eigen::Vector2d(x, y), kStillWeight, AnchorSource::still);
      }
}

// The collected anchors as the result's.
void store_anchors(AnchorList&& list, Correspondence& result) {
  const Eigen::Index n = static_cast<Eigen::Index>(list.size());
  result.anchors.from.resize(n, 2);
  result.anchors.to.resize(n, 2);
  result.anchors.weight.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    result.anchors.from.row(i) = list.from[static_cast<std::size_t>(i)].transpose();
    result.anchors.to.row(i) = list.to[static_cast<std::size_t>(i)].transpose();
    result.anchors.weight(i) = list.weight[static_cast<std::size_t>(i)];
  }
  result.source = std::move(list.source);
}

}  // namespace

Correspondence correspond(const KeyPoses& poses, const cv::Mat& regions_a, const cv::Mat& regions_b,
                          const CorrespondOptions& options) {
  ensure_valid(options);
  Correspondence result;
  Silhouettes sil = trace_silhouettes(poses, options.spacing);
  sil.partner = silhouette_partners(sil.a, sil.b, poses.kind == KeyPoseKind::mirror);
  result.contours_a.push_back(sil.a);
  result.contours_b.push_back(sil.b);
  add_region_contours(poses, regions_a, regions_b, options.spacing, result);

  cv::Mat grey_a, grey_b;
  cv::cvtColor(poses.a.bgr, grey_a, cv::COLOR_BGR2GRAY);
  cv::cvtColor(poses.b.bgr, grey_b, cv::COLOR_BGR2GRAY);
  match_feature_blocks(poses, grey_a, grey_b, options.spacing, options.blocks, result);
  const std::optional<FacePairs> face = face_pairs(poses);
  const Registration reg = register_poses(poses, grey_a, grey_b, sil, face, options);

  AnchorList list;
  add_landmark_anchors(face, list);
  const BlockCover blocks = add_block_anchors(result, reg, sil.count(), options, list);
  add_silhouette_anchors(poses, sil, reg, blocks.covered, options.spacing, list);
  if (options.use_flow)
    result.flow_candidates = add_flow_anchors(poses, reg, blocks.moved, options.flow_weight, list);
  add_ring_anchors(poses, list);
  if (poses.part.kind != "whole") add_still_anchors(poses, list);

  if (options.remove_crossings) result.removed_crossing = remove_crossings(list);
  store_anchors(std::move(list), result);
  return result;
}

}  // namespace charanim
