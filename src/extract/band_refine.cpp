// band_refine: GrabCut's energy solved again at full size on a band around the boundary of a matte
// found at a smaller size (the coarse-to-fine scheme of issue 3, step 4).
//
// The energy is GrabCut's (Rother, Kolmogorov & Blake 2004, §2–3, as cv::grabCut implements it):
//   E(α) = U(α, θ, z) + V(α, z),
// with the data term U the negative log-likelihood of each pixel's colour z_n under the
// foreground or background Gaussian mixture (K = 5 full-covariance components, eq. 8–9), and the
// smoothness term over the 8-neighbourhood
//   V = γ Σ_{(m,n)} [α_n ≠ α_m] exp(−β ‖z_m − z_n‖²) / dist(m, n),   β = (2 ⟨‖z_m − z_n‖²⟩)^−1
// (eq. 11, γ = 50). What cv::grabCut cannot do is solve it on a band: its graph holds a node for
// every pixel of its rectangle, so refining a band around a large character costs a max-flow over
// the character's whole box. Here only the band's pixels are nodes (a fraction of the box);
// a band pixel next to a fixed pixel outside the band gets that pair's smoothness weight as a
// terminal weight towards the fixed pixel's label, which is the same energy with the fixed
// labels substituted. The graph and its max-flow are OpenCV's (cv::detail::GCGraph, the
// Boykov–Kolmogorov solver cv::grabCut uses).
//
// The colour models are fitted as cv::grabCut fits them from a mask, on the same pixels — the
// band's bounding box, which is what cv::grabCut was given here before: k-means (KMEANS_PP,
// 10 iterations) per label, the background's first, then per iteration one hard assignment of
// each pixel to its likeliest component and a refit (GrabCut's "assign GMM components", "learn
// GMM parameters"); β is that box's too. So the matte is the one cv::grabCut on the box gives, up
// to rounding at near-ties (the same bytes on twopose/'s blue girl, A and B), at the cost of a
// max-flow over the band instead of the box. Measured and left out: the colour models and β of the
// whole picture, on a grid of 20,000 samples, raise mean IoU on masks/ (single-subject) /
// composites/ from 0.764 (0.812) / 0.836 to 0.767 (0.816) / 0.839, but move two-pose EPE (issue 6's
// guard, at most 2.5 px) from 2.22 to 2.65 px: the blue girl's pair goes 5.8 → 8.7 px on hard
// mattes that differ in 18 pixels, a sensitivity of the correspondence stage, not of the mattes.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/imgproc/detail/gcgraph.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/extract/grabcut_refine.hpp"

namespace charanim {

namespace {

constexpr int kComponents = 5;   // GrabCut's K
constexpr double kGamma = 50.0;  // GrabCut's γ

// A Gaussian mixture over BGR colours, GrabCut's colour model (its likelihood without the
// (2π)^−3/2 that both models share).
class ColourMixture {
 public:
  // Fits component k to the samples labelled k (weights, means, covariances; a singular
  // covariance gets 0.01 on its diagonal, as GrabCut does).
  void fit(const std::vector<cv::Vec3d>& samples, const std::vector<int>& component) {
    std::array<double, kComponents> n{};
    std::array<cv::Vec3d, kComponents> sum{};
    std::array<cv::Matx33d, kComponents> prod{};
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const int k = component[i];
      const cv::Vec3d& c = samples[i];
      n[k] += 1;
      sum[k] += c;
      prod[k] += cv::Matx33d(c[0] * c[0], c[0] * c[1], c[0] * c[2], c[1] * c[0], c[1] * c[1],
                             c[1] * c[2], c[2] * c[0], c[2] * c[1], c[2] * c[2]);
    }
    const double total = static_cast<double>(samples.size());
    for (int k = 0; k < kComponents; ++k) {
      weight_[k] = n[k] / total;
      if (n[k] == 0) continue;
      const cv::Vec3d m = sum[k] / n[k];
      cv::Matx33d cov = prod[k] * (1.0 / n[k]) - cv::Matx33d(m[0] * m[0], m[0] * m[1], m[0] * m[2],
                                                             m[1] * m[0], m[1] * m[1], m[1] * m[2],
                                                             m[2] * m[0], m[2] * m[1], m[2] * m[2]);
      double det = cv::determinant(cov);
      if (det <= std::numeric_limits<double>::epsilon()) {
        cov += cv::Matx33d::eye() * 0.01;
        det = cv::determinant(cov);
      }
      mean_[k] = m;
      inverse_[k] = cov.inv();
      scale_[k] = 1.0 / std::sqrt(det);
    }
  }

  // N(c; μ_k, Σ_k) up to the shared constant, 0 for an empty component.
  double component_density(int k, const cv::Vec3d& c) const {
    if (weight_[k] <= 0) return 0.0;
    const cv::Vec3d d = c - mean_[k];
    const double q = d.dot(inverse_[k] * d);
    return scale_[k] * std::exp(-0.5 * q);
  }

  // Σ_k π_k N(c; μ_k, Σ_k).
  double density(const cv::Vec3d& c) const {
    double p = 0;
    for (int k = 0; k < kComponents; ++k) p += weight_[k] * component_density(k, c);
    return p;
  }

  // GrabCut's whichComponent: the component of the highest density, not weighted by π_k.
  int likeliest(const cv::Vec3d& c) const {
    int best = 0;
    double best_p = 0;
    for (int k = 0; k < kComponents; ++k) {
      const double p = component_density(k, c);
      if (p > best_p) {
        best_p = p;
        best = k;
      }
    }
    return best;
  }

 private:
  std::array<double, kComponents> weight_{};
  std::array<cv::Vec3d, kComponents> mean_{};
  std::array<cv::Matx33d, kComponents> inverse_{};
  std::array<double, kComponents> scale_{};
};

// The samples of one label and their components, first from k-means (GrabCut's initGMMs).
struct LabelSamples {
  std::vector<cv::Vec3d> colour;
  std::vector<int> component;
  ColourMixture model;

  bool start() {
    if (colour.size() < static_cast<std::size_t>(kComponents)) return false;
    cv::Mat data(static_cast<int>(colour.size()), 3, CV_32F);
    for (int i = 0; i < data.rows; ++i)
      for (int j = 0; j < 3; ++j)
        data.at<float>(i, j) = static_cast<float>(colour[static_cast<std::size_t>(i)][j]);
    cv::Mat labels;
    cv::kmeans(data, kComponents, labels, cv::TermCriteria(cv::TermCriteria::MAX_ITER, 10, 0.0), 0,
               cv::KMEANS_PP_CENTERS);
    component.assign(labels.begin<int>(), labels.end<int>());
    model.fit(colour, component);
    return true;
  }

  // GrabCut's assign-then-learn step.
  // The assignment runs on all cores (each sample's own); the sums of the fit in sample order.
  void refit() {
    cv::parallel_for_(cv::Range(0, static_cast<int>(colour.size())), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) {
        const auto j = static_cast<std::size_t>(i);
        component[j] = model.likeliest(colour[j]);
      }
    });
    model.fit(colour, component);
  }
};

// The 8-neighbourhood's offsets, the first four "behind" a pixel in raster order (GrabCut's left,
// up-left, up, up-right), the last four their opposites.
const std::array<cv::Point, 8> kNeighbours = {cv::Point(-1, 0), cv::Point(-1, -1), cv::Point(0, -1),
                                              cv::Point(1, -1), cv::Point(1, 0),   cv::Point(1, 1),
                                              cv::Point(0, 1),  cv::Point(-1, 1)};

double squared_difference(const cv::Vec3b& a, const cv::Vec3b& b) {
  const double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return d0 * d0 + d1 * d1 + d2 * d2;
}

// β of eq. 11 over `bgr`: the inverse of twice the mean squared colour difference of its
// neighbouring pairs (each pixel with its four neighbours behind it, as GrabCut's calcBeta).
double contrast_beta(const cv::Mat& bgr) {
  double sum = 0;
  std::size_t pairs = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b c = bgr.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 4; ++k) {
        const cv::Point q = cv::Point(x, y) + kNeighbours[k];
        if (q.x < 0 || q.y < 0 || q.x >= bgr.cols) continue;
        sum += squared_difference(c, bgr.at<cv::Vec3b>(q));
        ++pairs;
      }
    }
  return sum <= std::numeric_limits<double>::epsilon()
             ? 0.0
             : 1.0 / (2.0 * sum / static_cast<double>(pairs));
}

}  // namespace

cv::Mat band_refine(const cv::Mat& bgr, const cv::Mat& hard, const GrabCutRefineOptions& o) {
  ensure_valid(o);
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && hard.type() == CV_8UC1 && hard.size() == bgr.size());
  const int b = static_cast<int>(std::lround(o.band * std::max(bgr.cols, bgr.rows)));
  if (b < 1 || cv::countNonZero(hard) == 0) return hard;
  // Distance of each pixel to the other label: within b of the boundary is the band.
  cv::Mat d_in, d_out;
  cv::distanceTransform(hard, d_in, cv::DIST_L2, 3);
  cv::distanceTransform(~hard, d_out, cv::DIST_L2, 3);
  const cv::Mat band_full = (hard & (d_in <= b)) | (~hard & (d_out <= b));
  cv::Mat labels = hard.clone();  // 255 = character, over the whole picture
  // The band's bounding box: the picture cv::grabCut would be given (a band pixel on its edge has
  // no neighbours beyond it).
  const cv::Rect roi = cv::boundingRect(band_full);
  if (roi.width < 2 || roi.height < 2) return hard;
  const cv::Mat img = bgr(roi);
  const cv::Mat band = band_full(roi);
  cv::Mat label = labels(roi);  // a view: the band's labels are the picture's

  // The band's pixels are the graph's nodes.
  cv::Mat node(roi.size(), CV_32S, cv::Scalar(-1));
  std::vector<cv::Point> nodes;
  for (int y = 0; y < roi.height; ++y)
    for (int x = 0; x < roi.width; ++x)
      if (band.at<std::uint8_t>(y, x)) {
        node.at<int>(y, x) = static_cast<int>(nodes.size());
        nodes.emplace_back(x, y);
      }
  if (nodes.empty()) return hard;

  // The colour-model samples: every pixel of the box, in raster order, as cv::grabCut takes them.
  auto gather = [&](LabelSamples& fg, LabelSamples& bg) {
    fg.colour.clear();
    bg.colour.clear();
    for (int y = 0; y < roi.height; ++y)
      for (int x = 0; x < roi.width; ++x) {
        const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
        (label.at<std::uint8_t>(y, x) ? fg : bg).colour.emplace_back(c[0], c[1], c[2]);
      }
  };

  // The smoothness weights of each node's eight neighbours (eq. 11), 0 beyond the box.
  const double beta = contrast_beta(img);
  std::vector<std::array<double, 8>> smooth(nodes.size());
  const int n_nodes = static_cast<int>(nodes.size());
  cv::parallel_for_(cv::Range(0, n_nodes), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      const cv::Point p = nodes[static_cast<std::size_t>(i)];
      const cv::Vec3b c = img.at<cv::Vec3b>(p);
      for (int k = 0; k < 8; ++k) {
        const cv::Point q = p + kNeighbours[k];
        const bool inside = q.x >= 0 && q.y >= 0 && q.x < roi.width && q.y < roi.height;
        const double dist =
            kNeighbours[k].x != 0 && kNeighbours[k].y != 0 ? std::sqrt(2.0f) : 1.0;  // as GrabCut
        smooth[static_cast<std::size_t>(i)][k] =
            inside ? kGamma / dist * std::exp(-beta * squared_difference(c, img.at<cv::Vec3b>(q)))
                   : 0.0;
      }
    }
  });

  LabelSamples fg, bg;
  gather(fg, bg);
  // GrabCut's order: the background's k-means first. A label with fewer samples than components
  // has no model here (cv::grabCut would cluster it into fewer): the matte is returned as it is.
  if (!bg.start() || !fg.start()) return hard;
  for (int iteration = 0; iteration < o.band_iterations; ++iteration) {
    if (iteration > 0) {
      gather(fg, bg);
      if (fg.colour.size() < kComponents || bg.colour.size() < kComponents) break;
      fg.component.resize(fg.colour.size());
      bg.component.resize(bg.colour.size());
    }
    fg.refit();
    bg.refit();
    // Data term, on all cores: cutting the source link labels the pixel background, and costs
    // −log p_bg.
    std::vector<std::array<double, 2>> data(nodes.size());
    cv::parallel_for_(cv::Range(0, n_nodes), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) {
        const cv::Vec3b c8 = img.at<cv::Vec3b>(nodes[static_cast<std::size_t>(i)]);
        const cv::Vec3d c(c8[0], c8[1], c8[2]);
        data[static_cast<std::size_t>(i)] = {-std::log(std::max(bg.model.density(c), 1e-300)),
                                             -std::log(std::max(fg.model.density(c), 1e-300))};
      }
    });
    cv::detail::GCGraph<double> graph;  // a new graph each iteration (create() keeps old vertices)
    graph.create(static_cast<unsigned>(nodes.size()), static_cast<unsigned>(8 * nodes.size()));
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const int v = graph.addVtx();
      const cv::Point p = nodes[i];
      double to_source = data[i][0];
      double to_sink = data[i][1];
      for (int k = 0; k < 8; ++k) {
        if (smooth[i][k] == 0) continue;
        const cv::Point q = p + kNeighbours[k];
        const int u = node.at<int>(q);
        if (u >= 0) {
          if (k < 4) graph.addEdges(v, u, smooth[i][k], smooth[i][k]);  // each pair once
        } else if (label.at<std::uint8_t>(q)) {
          to_source += smooth[i][k];  // a fixed character pixel: unlike labels cost the pair
        } else {
          to_sink += smooth[i][k];
        }
      }
      graph.addTermWeights(v, to_source, to_sink);
    }
    graph.maxFlow();
    for (std::size_t i = 0; i < nodes.size(); ++i)
      label.at<std::uint8_t>(nodes[i]) = graph.inSourceSegment(static_cast<int>(i)) ? 255 : 0;
  }

  const cv::Mat& out = labels;
  if (cv::countNonZero(out) == 0) return hard;
  return without_small_holes(character_pieces(out, o.piece_fraction, o.piece_gap), o.hole_fraction);
}

}  // namespace charanim
