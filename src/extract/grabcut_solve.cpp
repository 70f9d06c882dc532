// grabcut_solve: GrabCut's iterations on the free pixels of a mask, with the max-flow reused from
// one iteration to the next (include/charanim/extract/grabcut_solve.hpp).
//
// The energy is GrabCut's (Rother, Kolmogorov & Blake 2004, §2–3, as cv::grabCut implements it):
//   E(α) = U(α, θ, z) + V(α, z),
// with the data term U the negative log-likelihood of each pixel's colour z_n under the
// foreground or background Gaussian mixture (K = 5 full-covariance components, eq. 8–9), and the
// smoothness term over the 8-neighbourhood
//   V = γ Σ_{(m,n)} [α_n ≠ α_m] exp(−β ‖z_m − z_n‖²) / dist(m, n),   β = (2 ⟨‖z_m − z_n‖²⟩)^−1
// (eq. 11, γ = 50). A free pixel is a node with terminal weights (−log p_bg, −log p_fg) — cutting
// its source link makes it background — plus, for each definite neighbour, that pair's weight
// towards the neighbour's label (the energy with the definite labels substituted).
//
// Between iterations only the colour models change, so only the terminal weights: the new ones
// are added to the residual graph as differences (maxflow's add_tweights keeps one net residual
// per node, so a decrease is a reparametrisation, not a negative capacity), the nodes are marked
// and the max-flow continues from the previous flow and search trees (Kohli & Torr 2005,
// "Efficiently solving dynamic Markov random fields using graph cuts"). The cut is a minimum cut
// of the new energy either way; it is the one cv::grabCut finds wherever the minimum cut is unique
// (with every k-means started on all pixels, start_step 1). Where it is not — flat-coloured
// drawings, whose equal neighbours give exactly equal weights, so several cuts cost the same to
// rounding — the two solvers may pick different ones.

#include "charanim/extract/grabcut_solve.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <new>
#include <vector>

#include <maxflow.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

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

  // k-means into K clusters, or as many as there are samples (as cv::grabCut 4.x), on every
  // `step`-th sample (1: all of them, as cv::grabCut); the model is fitted to those.
  void start(int step) {
    CHARANIM_ASSERT(!colour.empty() && step >= 1);
    const auto stride = static_cast<std::size_t>(step);
    std::vector<cv::Vec3d> used;
    if (stride > 1)
      for (std::size_t i = 0; i < colour.size(); i += stride) used.push_back(colour[i]);
    const std::vector<cv::Vec3d>& samples = stride > 1 ? used : colour;
    cv::Mat data(static_cast<int>(samples.size()), 3, CV_32F);
    for (int i = 0; i < data.rows; ++i)
      for (int j = 0; j < 3; ++j)
        data.at<float>(i, j) = static_cast<float>(samples[static_cast<std::size_t>(i)][j]);
    cv::Mat labels;
    cv::kmeans(data, std::min(kComponents, data.rows), labels,
               cv::TermCriteria(cv::TermCriteria::MAX_ITER, 10, 0.0), 0, cv::KMEANS_PP_CENTERS);
    component.assign(labels.begin<int>(), labels.end<int>());
    model.fit(samples, component);
  }

  // GrabCut's assign-then-learn step.
  // The assignment runs on all cores (each sample's own); the sums of the fit in sample order.
  void refit() {
    component.resize(colour.size());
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

// The smoothness weight of eq. 11 of the pair of p and its neighbour kNeighbours[k] (inside the
// picture), γ / dist · exp(−β ‖z_m − z_n‖²), dist = √2 on a diagonal as GrabCut's (float) √2.
double pair_weight(const cv::Mat& bgr, double beta, cv::Point p, int k) {
  const double dist = kNeighbours[k].x != 0 && kNeighbours[k].y != 0 ? std::sqrt(2.0f) : 1.0;
  return kGamma / dist *
         std::exp(-beta *
                  squared_difference(bgr.at<cv::Vec3b>(p), bgr.at<cv::Vec3b>(p + kNeighbours[k])));
}

bool is_free(std::uint8_t label) { return label == cv::GC_PR_BGD || label == cv::GC_PR_FGD; }
bool is_character(std::uint8_t label) { return label == cv::GC_FGD || label == cv::GC_PR_FGD; }

using Graph = maxflow::Graph_DDD;

// maxflow's allocation failure handler: an exception instead of its exit(1).
void out_of_memory(const char*) { throw std::bad_alloc(); }

}  // namespace

GrabCutPairs::GrabCutPairs(const cv::Mat& bgr)
    : weights(bgr.size(), CV_64FC4, cv::Scalar::all(0)), beta(contrast_beta(bgr)) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3);
  cv::parallel_for_(cv::Range(0, bgr.rows), [&](const cv::Range& r) {
    for (int y = r.start; y < r.end; ++y)
      for (int x = 0; x < bgr.cols; ++x)
        for (int k = 0; k < 4; ++k) {
          const cv::Point q = cv::Point(x, y) + kNeighbours[k];
          if (q.x < 0 || q.y < 0 || q.x >= bgr.cols) continue;
          weights.at<cv::Vec4d>(y, x)[k] = pair_weight(bgr, beta, {x, y}, k);
        }
  });
}

namespace {

// The free pixels are the graph's nodes, in raster order: `index` maps a pixel to its node (−1:
// definite), `at` a node to its pixel.
struct FreeNodes {
  cv::Mat index;
  std::vector<cv::Point> at;
};

FreeNodes free_nodes(const cv::Mat& mask) {
  FreeNodes n{cv::Mat(mask.size(), CV_32S, cv::Scalar(-1)), {}};
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x)
      if (is_free(mask.at<std::uint8_t>(y, x))) {
        n.index.at<int>(y, x) = static_cast<int>(n.at.size());
        n.at.emplace_back(x, y);
      }
  return n;
}

// Each label's colour samples: every pixel, in raster order, as cv::grabCut takes them.
void gather(const cv::Mat& bgr, const cv::Mat& mask, LabelSamples& fg, LabelSamples& bg) {
  fg.colour.clear();
  bg.colour.clear();
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b c = bgr.at<cv::Vec3b>(y, x);
      (is_character(mask.at<std::uint8_t>(y, x)) ? fg : bg).colour.emplace_back(c[0], c[1], c[2]);
    }
  if (fg.colour.empty() || bg.colour.empty()) {
    throw Error(ErrorCode::nothing_to_animate,
                std::string("no character found: GrabCut has no ") +
                    (fg.colour.empty() ? "character" : "background") + " pixel to learn from");
  }
}

// The smoothness weights of each node's pairs with the free neighbours behind it (its edges,
// eq. 11; 0 beyond the picture), and the weights towards its definite neighbours, which join
// its terminal weights. A pair with a free neighbour ahead is that neighbour's edge.
struct NodeWeights {
  std::vector<std::array<double, 4>> smooth;
  std::vector<std::array<double, 2>> fixed;  // towards source (character), sink
};

NodeWeights node_weights(const cv::Mat& bgr, const cv::Mat& mask, const FreeNodes& nodes,
                         const GrabCutPairs* pairs) {
  const cv::Size size = bgr.size();
  CHARANIM_ASSERT(!pairs || pairs->weights.size() == size);
  const double beta = pairs ? pairs->beta : contrast_beta(bgr);
  NodeWeights nw{std::vector<std::array<double, 4>>(nodes.at.size()),
                 std::vector<std::array<double, 2>>(nodes.at.size())};
  cv::parallel_for_(cv::Range(0, static_cast<int>(nodes.at.size())), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      const auto j = static_cast<std::size_t>(i);
      const cv::Point p = nodes.at[j];
      nw.fixed[j] = {0.0, 0.0};
      for (int k = 0; k < 8; ++k) {
        const cv::Point q = p + kNeighbours[k];
        const bool inside = q.x >= 0 && q.y >= 0 && q.x < size.width && q.y < size.height;
        const bool free_neighbour = inside && nodes.index.at<int>(q) >= 0;
        if (!inside || (k >= 4 && free_neighbour)) {
          if (k < 4) nw.smooth[j][static_cast<std::size_t>(k)] = 0.0;
          continue;
        }
        // The table holds each pair once, at the pixel ahead of it (‖z_m − z_n‖² is symmetric).
        const double w = pairs ? (k < 4 ? pairs->weights.at<cv::Vec4d>(p)[k]
                                        : pairs->weights.at<cv::Vec4d>(q)[k - 4])
                               : pair_weight(bgr, beta, p, k);
        if (k < 4) nw.smooth[j][static_cast<std::size_t>(k)] = w;
        if (w == 0 || free_neighbour) continue;
        // A definite neighbour: labels unlike it cost the pair.
        nw.fixed[j][is_character(mask.at<std::uint8_t>(q)) ? 0 : 1] += w;
      }
    }
  });
  return nw;
}

// Data term: cutting the source link labels the pixel background, and costs −log p_bg.
void data_terms(const cv::Mat& bgr, const FreeNodes& nodes, const NodeWeights& nw,
                const LabelSamples& fg, const LabelSamples& bg,
                std::vector<std::array<double, 2>>& terminal) {
  cv::parallel_for_(cv::Range(0, static_cast<int>(nodes.at.size())), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      const auto j = static_cast<std::size_t>(i);
      const cv::Vec3b c8 = bgr.at<cv::Vec3b>(nodes.at[j]);
      const cv::Vec3d c(c8[0], c8[1], c8[2]);
      terminal[j] = {-std::log(std::max(bg.model.density(c), 1e-300)) + nw.fixed[j][0],
                     -std::log(std::max(fg.model.density(c), 1e-300)) + nw.fixed[j][1]};
    }
  });
}

// The first iteration's graph, solved.
std::unique_ptr<Graph> first_cut(const FreeNodes& nodes, const NodeWeights& nw,
                                 const std::vector<std::array<double, 2>>& terminal) {
  const int n_nodes = static_cast<int>(nodes.at.size());
  auto graph = std::make_unique<Graph>(n_nodes, 4 * n_nodes, out_of_memory);
  graph->add_node(n_nodes);
  for (int i = 0; i < n_nodes; ++i) {
    const auto j = static_cast<std::size_t>(i);
    for (int k = 0; k < 4; ++k) {  // each pair of free neighbours once
      if (nw.smooth[j][k] == 0) continue;
      const int u = nodes.index.at<int>(nodes.at[j] + kNeighbours[k]);
      if (u >= 0) graph->add_edge(i, u, nw.smooth[j][k], nw.smooth[j][k]);
    }
    graph->add_tweights(i, terminal[j][0], terminal[j][1]);
  }
  graph->maxflow();
  return graph;
}

// A later iteration: only the terminal weights have changed; add the differences, mark the
// nodes, and go on from the last flow and trees.
void next_cut(Graph& graph, const std::vector<std::array<double, 2>>& terminal,
              const std::vector<std::array<double, 2>>& previous) {
  for (std::size_t j = 0; j < terminal.size(); ++j) {
    const int i = static_cast<int>(j);
    graph.add_tweights(i, terminal[j][0] - previous[j][0], terminal[j][1] - previous[j][1]);
    graph.mark_node(i);
  }
  graph.maxflow(true);
}

}  // namespace

void grabcut_solve(const cv::Mat& bgr, cv::Mat& mask, int iterations, const GrabCutPairs* pairs,
                   int start_step) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && mask.type() == CV_8UC1 && mask.size() == bgr.size());
  CHARANIM_ASSERT(iterations >= 1 && start_step >= 1);
  const FreeNodes nodes = free_nodes(mask);
  const int n_nodes = static_cast<int>(nodes.at.size());
  LabelSamples fg, bg;
  gather(bgr, mask, fg, bg);
  const NodeWeights nw = node_weights(bgr, mask, nodes, pairs);

  // GrabCut's order: the background's k-means first (drawn from cv::theRNG() even when nothing
  // is free, so that what the thread draws next is what it draws after cv::grabCut).
  bg.start(start_step);
  fg.start(start_step);
  if (n_nodes == 0) return;  // the labels are the mask's
  std::unique_ptr<Graph> graph;
  std::vector<std::array<double, 2>> terminal(nodes.at.size()), previous;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    if (iteration > 0) gather(bgr, mask, fg, bg);
    fg.refit();
    bg.refit();
    data_terms(bgr, nodes, nw, fg, bg, terminal);
    if (!graph) graph = first_cut(nodes, nw, terminal);
    else next_cut(*graph, terminal, previous);
    previous = terminal;
    for (int i = 0; i < n_nodes; ++i)
      mask.at<std::uint8_t>(nodes.at[static_cast<std::size_t>(i)]) =
          graph->what_segment(i) == Graph::SOURCE ? cv::GC_PR_FGD : cv::GC_PR_BGD;
  }
}

}  // namespace charanim
