#include "charanim/extract/character_regions.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/saliency.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/image.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> CharacterRegionOptions::validate() const {
  return first_problem({check_range("regions.select_ratio", select_ratio, 0.0, 1.0),
                        check_range("regions.strict_select_ratio", strict_select_ratio, 0.0, 1.0)});
}

namespace {

// Tuned by hand on photographs and cartoons; none of them is a user's choice.
constexpr double kMinRegionFraction = 0.001;  // components under this share of the picture are specks
constexpr int kBorderClusters = 8;            // k-means clusters of the background colours
constexpr double kBorderBand = 0.03;          // frame band sampled for them, share of the short side
constexpr double kColourSigma = 14.0;         // σ of the colour distinctness, Lab units
constexpr double kColourWeight = 0.75;        // w_c: colour distinctness carries most of the prior
constexpr double kSaliencyWeight = 0.25;      // w_s
constexpr double kCentreSigma = 0.35;         // σ of the centre prior, share of width / height
constexpr double kMinScore = 0.2;             // candidate: score ≥ this, whatever the best
constexpr double kMinCandidateFraction = 0.003;  // candidate: area ≥ this share of the picture
constexpr double kLinkDistance = 0.015;       // candidates nearer than this share of the long side join
constexpr double kPhaseContact = 0.2;         // border-phase regions with frame pixels / √area above this are background
constexpr double kBackgroundContact = 1.2;    // any region with BndCon above this is background
constexpr double kContactSigma = 1.0;         // σ_b of w_bg = 1 − exp(−BndCon² / 2σ_b²)
constexpr double kGeodesicSigma = 10.0;       // σ_clr of the geodesic spanning weights, Lab units
constexpr double kGeodesicClip = 7.0;         // colour steps below this (Lab) cost nothing on a geodesic path
constexpr double kContrastSpatialSigma = 0.25;  // σ_spa of the contrast's spatial weights, share of the diagonal
constexpr double kBottomWeight = 0.3;  // a bottom frame pixel's share of contact: subjects are cut by the bottom edge
constexpr double kMinClusterShare = 0.05;  // border colour clusters smaller than this are dropped


// 1 − exp(−d²/2σ²), d = Lab distance to the nearest cluster of the background colours, sampled
// from `model` (CV_8U). Clusters holding less than kMinClusterShare of the samples are dropped
// (stray pixels of the character).
cv::Mat colour_distinctness(const cv::Mat& lab, const cv::Mat& model) {
  std::vector<cv::Vec3f> samples;
  const int total = cv::countNonZero(model);
  const int stride = std::max(1, total / 6000);  // enough samples for k-means, bounded cost
  int seen = 0;
  for (int y = 0; y < lab.rows; ++y) {
    const std::uint8_t* m = model.ptr<std::uint8_t>(y);
    for (int x = 0; x < lab.cols; ++x)
      if (m[x] && (seen++ % stride) == 0) samples.push_back(lab.at<cv::Vec3f>(y, x));
  }
  cv::Mat out(lab.size(), CV_32F, cv::Scalar(1));
  if (samples.empty()) return out;
  const int k = std::min<int>(kBorderClusters, static_cast<int>(samples.size()));
  cv::Mat labels, centres;
  cv::kmeans(cv::Mat(samples).reshape(1), k, labels,
             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.5), 1,
             cv::KMEANS_PP_CENTERS, centres);
  std::vector<int> count(k, 0);
  for (int i = 0; i < labels.rows; ++i) ++count[labels.at<int>(i)];
  std::vector<cv::Vec3f> kept;
  for (int c = 0; c < k; ++c)
    if (count[c] >= kMinClusterShare * samples.size()) kept.push_back(centres.at<cv::Vec3f>(c));
  const float inv = static_cast<float>(1.0 / (2 * kColourSigma * kColourSigma));
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    float* d = out.ptr<float>(y);
    for (int x = 0; x < lab.cols; ++x) {
      float best = 1e30f;
      for (const cv::Vec3f& q : kept) {
        const float a = p[x][0] - q[0], b = p[x][1] - q[1], e = p[x][2] - q[2];
        best = std::min(best, a * a + b * b + e * e);
      }
      d[x] = 1.0f - std::exp(-best * inv);
    }
  }
  return out;
}

cv::Mat saliency_map(const cv::Mat& bgr) {
  cv::Ptr<cv::saliency::StaticSaliencyFineGrained> s = cv::saliency::StaticSaliencyFineGrained::create();
  cv::Mat map;
  if (!s->computeSaliency(bgr, map) || map.empty()) return cv::Mat(bgr.size(), CV_32F, cv::Scalar(0));
  cv::Mat f;
  map.convertTo(f, CV_32F);
  cv::GaussianBlur(f, f, cv::Size(0, 0), std::max(1.0, 0.01 * std::max(bgr.cols, bgr.rows)));
  double hi = 0;
  cv::minMaxLoc(f, nullptr, &hi);
  if (hi > 0) f /= hi;
  return f;
}

cv::Mat centre_prior(cv::Size size, double sigma) {
  cv::Mat out(size, CV_32F);
  const double cx = 0.5 * (size.width - 1), cy = 0.5 * (size.height - 1);
  const double sx = sigma * size.width, sy = sigma * size.height;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const double dx = (x - cx) / sx, dy = (y - cy) / sy;
      out.at<float>(y, x) = static_cast<float>(std::exp(-0.5 * (dx * dx + dy * dy)));
    }
  return out;
}


// 1. The connected regions of equal phase in `out.components` (1 … n, 0 = speck) and `out.info`.
void label_regions(const cv::Mat& phases, int max_phase, CharacterRegions& out) {
  out.components = cv::Mat(phases.size(), CV_32S, cv::Scalar(0));
  int next_label = 1;
  const double min_area = kMinRegionFraction * static_cast<double>(phases.total());
  for (int k = 0; k <= max_phase; ++k) {
    cv::Mat cc, stats, centroids;
    const int n = cv::connectedComponentsWithStats(phases == k, cc, stats, centroids, 8, CV_32S);
    for (int i = 1; i < n; ++i) {
      const int area = stats.at<int>(i, cv::CC_STAT_AREA);
      if (area < min_area) continue;
      RegionInfo r;
      r.label = next_label;
      r.phase = k;
      r.area = area;
      r.box = cv::Rect(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
      out.components.setTo(next_label, cc == i);
      out.info.push_back(r);
      ++next_label;
    }
  }
}

// Frame pixels of each region (index = label) and of each phase, bottom pixels at kBottomWeight.
struct FrameContact {
  std::vector<double> region, phase;
};

FrameContact frame_contact(const cv::Mat& phases, const cv::Mat& components, int n, int max_phase) {
  const int W = phases.cols, H = phases.rows;
  FrameContact f{std::vector<double>(n + 1, 0.0), std::vector<double>(max_phase + 1, 0.0)};
  for (int y = 0; y < H; ++y) {
    const int* c = components.ptr<int>(y);
    for (int x = 0; x < W; ++x) {
      const bool side = x == 0 || x == W - 1 || y == 0;
      if (!side && y != H - 1) continue;
      f.phase[phases.at<int>(y, x)] += side ? 1.0 : kBottomWeight;
      f.region[c[x]] += side ? 1.0 : kBottomWeight;
    }
  }
  return f;
}

// The region graph: mean Lab colour, centroid and adjacency of the regions (index = label).
struct RegionGraph {
  std::vector<cv::Vec3d> colour;
  std::vector<cv::Point2d> centroid;
  std::vector<std::vector<std::uint8_t>> adjacent;
  double distance(int a, int b) const { return cv::norm(colour[a] - colour[b]); }
};

RegionGraph region_graph(const cv::Mat& lab, const CharacterRegions& out) {
  const int W = lab.cols, H = lab.rows, n = static_cast<int>(out.info.size());
  RegionGraph g{std::vector<cv::Vec3d>(n + 1, cv::Vec3d(0, 0, 0)),
                std::vector<cv::Point2d>(n + 1, cv::Point2d(0, 0)),
                std::vector<std::vector<std::uint8_t>>(n + 1, std::vector<std::uint8_t>(n + 1, 0))};
  for (int y = 0; y < H; ++y) {
    const int* c = out.components.ptr<int>(y);
    const int* down = out.components.ptr<int>(std::min(y + 1, H - 1));
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    for (int x = 0; x < W; ++x) {
      g.colour[c[x]] += cv::Vec3d(p[x][0], p[x][1], p[x][2]);
      g.centroid[c[x]] += cv::Point2d(x, y);
      if (c[x] == 0) continue;
      if (x + 1 < W && c[x + 1] != 0 && c[x + 1] != c[x]) g.adjacent[c[x]][c[x + 1]] = g.adjacent[c[x + 1]][c[x]] = 1;
      if (down[x] != 0 && down[x] != c[x]) g.adjacent[c[x]][down[x]] = g.adjacent[down[x]][c[x]] = 1;
    }
  }
  for (const RegionInfo& r : out.info) {
    g.colour[r.label] /= static_cast<double>(r.area);
    g.centroid[r.label] *= 1.0 / r.area;
  }
  return g;
}

// 2. Boundary connectivity through the region graph (Zhu et al. 2014, Eq. 2–4): geodesic colour
// distances between regions give a soft spanning area and frame length per region.
std::vector<double> boundary_connectivity(const RegionGraph& g, const std::vector<RegionInfo>& info,
                                          const std::vector<double>& contact) {
  const int n = static_cast<int>(info.size());
  std::vector<double> bndcon(n + 1, 0.0);
  const double s2 = 2.0 * kGeodesicSigma * kGeodesicSigma;
  std::vector<double> dist(n + 1);
  for (int src = 1; src <= n; ++src) {
    std::fill(dist.begin(), dist.end(), 1e30);
    std::vector<std::uint8_t> done(n + 1, 0);
    dist[src] = 0;
    for (int step = 0; step < n; ++step) {  // Dijkstra, dense (n is a few hundred at most)
      int u = -1;
      for (int v = 1; v <= n; ++v)
        if (!done[v] && (u < 0 || dist[v] < dist[u])) u = v;
      if (u < 0 || dist[u] >= 1e29) break;
      done[u] = 1;
      for (int v = 1; v <= n; ++v) {
        if (!g.adjacent[u][v] || done[v]) continue;
        double w = g.distance(u, v);
        if (w < kGeodesicClip) w = 0;  // Zhu et al.: small colour steps are free
        dist[v] = std::min(dist[v], dist[u] + w);
      }
    }
    double span = 0, len = 0;
    for (int q = 1; q <= n; ++q) {
      if (dist[q] >= 1e29) continue;
      const double k = std::exp(-dist[q] * dist[q] / s2);
      span += k * info[q - 1].area;
      len += k * contact[q];
    }
    bndcon[src] = len / std::sqrt(std::max(1.0, span));
  }
  return bndcon;
}

// Background: the border's phase where it touches the frame, and every region strongly
// connected to the frame (`out.background`, RegionInfo::background). Returns w_bg per label.
std::vector<double> mark_background(const std::vector<double>& bndcon,
                                    const std::vector<double>& contact, CharacterRegions& out) {
  out.background = cv::Mat(out.components.size(), CV_8U, cv::Scalar(0));
  std::vector<double> wbg(out.info.size() + 1, 0.0);
  for (RegionInfo& r : out.info) {
    r.border_contact = bndcon[r.label];
    const double direct = contact[r.label] / std::sqrt(static_cast<double>(r.area));
    r.background = (r.phase == out.background_phase && direct > kPhaseContact) ||
                   r.border_contact > kBackgroundContact;
    const double b = r.border_contact / kContactSigma;
    wbg[r.label] = r.background ? 1.0 : 1.0 - std::exp(-0.5 * b * b);
    if (r.background) out.background.setTo(255, out.components == r.label);
  }
  return wbg;
}

// Where the background colours are sampled: the background regions and the top, left and right
// band of the frame.
cv::Mat background_sample_mask(const cv::Mat& background) {
  const int W = background.cols, H = background.rows;
  cv::Mat model = background.clone();
  const int band = std::max(2, static_cast<int>(std::lround(kBorderBand * std::min(W, H))));
  model(cv::Rect(0, 0, W, band)).setTo(255);
  model(cv::Rect(0, 0, band, H)).setTo(255);
  model(cv::Rect(W - band, 0, band, H)).setTo(255);
  return model;
}

// Background-weighted contrast (Zhu et al. 2014, Eq. 5) per label: colour distance to the
// regions around, weighted by their background probability and spatial closeness, over its
// maximum.
std::vector<double> weighted_contrast(const RegionGraph& g, const std::vector<RegionInfo>& info,
                                      const std::vector<double>& wbg, cv::Size size) {
  std::vector<double> contrast(info.size() + 1, 0.0);
  double max_contrast = 1e-9;
  const double diag2 = static_cast<double>(size.width) * size.width +
                       static_cast<double>(size.height) * size.height;
  const double ss = 2.0 * kContrastSpatialSigma * kContrastSpatialSigma * diag2;
  for (const RegionInfo& r : info) {
    double c = 0, wsum = 0;
    for (const RegionInfo& q : info) {
      if (q.label == r.label) continue;
      const cv::Point2d d = g.centroid[r.label] - g.centroid[q.label];
      const double ws = std::exp(-(d.x * d.x + d.y * d.y) / ss) * q.area;
      c += g.distance(r.label, q.label) * ws * wbg[q.label];
      wsum += ws;
    }
    contrast[r.label] = wsum > 0 ? c / wsum : 0;
    max_contrast = std::max(max_contrast, contrast[r.label]);
  }
  for (double& c : contrast) c /= max_contrast;
  return contrast;
}

// 3. The per-pixel prior (`out.prior`) and each region's character score; returns the best score.
double score_regions(const cv::Mat& bgr, const cv::Mat& lab, const RegionGraph& g,
                     const std::vector<double>& wbg, CharacterRegions& out) {
  const cv::Mat distinct = colour_distinctness(lab, background_sample_mask(out.background));
  const cv::Mat sal = saliency_map(bgr);
  const cv::Mat centre = centre_prior(bgr.size(), kCentreSigma);
  out.prior = (kColourWeight * distinct + kSaliencyWeight * sal) /
              std::max(1e-9, kColourWeight + kSaliencyWeight);
  const std::size_t n = out.info.size();
  std::vector<double> sum_prior(n + 1, 0.0), sum_centre(n + 1, 0.0);
  for (int y = 0; y < bgr.rows; ++y) {
    const int* c = out.components.ptr<int>(y);
    const float* p = out.prior.ptr<float>(y);
    const float* q = centre.ptr<float>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      sum_prior[c[x]] += p[x];
      sum_centre[c[x]] += q[x];
    }
  }
  const std::vector<double> contrast = weighted_contrast(g, out.info, wbg, bgr.size());
  double best = 0;
  for (RegionInfo& r : out.info) {
    if (r.background) continue;
    const double mean_prior = sum_prior[r.label] / r.area;
    const double mean_centre = sum_centre[r.label] / r.area;
    const double appearance = 0.5 * mean_prior + 0.5 * contrast[r.label];
    r.score = appearance * (0.5 + 0.5 * mean_centre) * (1.0 - wbg[r.label]);
    best = std::max(best, r.score);
  }
  return best;
}

// 4. The labels of the best group among the regions scoring at least `ratio` × `best`: the
// candidates, joined where they lie within kLinkDistance of each other, and the group with the
// largest score × area (the large, central, distinct one).
std::vector<int> choose_group(const CharacterRegions& out, double ratio, double best) {
  const cv::Size size = out.components.size();
  const int link = std::max(
      1, static_cast<int>(std::lround(kLinkDistance * std::max(size.width, size.height))));
  cv::Mat candidates(size, CV_8U, cv::Scalar(0));
  std::vector<int> candidate_labels;
  for (const RegionInfo& r : out.info) {
    if (r.background || r.score < kMinScore || r.score < ratio * best) continue;
    if (r.area < kMinCandidateFraction * static_cast<double>(out.components.total())) continue;
    candidates.setTo(255, out.components == r.label);
    candidate_labels.push_back(r.label);
  }
  if (candidate_labels.empty()) return candidate_labels;
  cv::Mat linked, groups;
  cv::dilate(candidates, linked,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * link + 1, 2 * link + 1)));
  const int ng = cv::connectedComponents(linked, groups, 8, CV_32S);
  std::vector<double> group_mass(ng, 0.0);
  std::vector<int> group_of(out.info.size() + 1, 0);
  for (int label : candidate_labels) {
    const RegionInfo& r = out.info[label - 1];
    // Any pixel of the region gives its group (the dilation keeps a region inside one group).
    std::vector<cv::Point> pts;
    cv::findNonZero(out.components(r.box) == label, pts);
    group_of[label] = groups.at<int>(pts.front() + r.box.tl());
    group_mass[group_of[label]] += r.score * r.area;
  }
  const int chosen = static_cast<int>(std::max_element(group_mass.begin(), group_mass.end()) -
                                      group_mass.begin());
  std::vector<int> members;
  for (int label : candidate_labels)
    if (group_of[label] == chosen) members.push_back(label);
  return members;
}

cv::Rect box_of(const std::vector<RegionInfo>& info, const std::vector<int>& labels) {
  cv::Rect box;
  for (int label : labels) box = box.area() ? box | info[label - 1].box : info[label - 1].box;
  return box;
}

}  // namespace

CharacterRegions find_character_regions(const cv::Mat& bgr, const cv::Mat& phases,
                                        const CharacterRegionOptions& o) {
  ensure_valid(o);
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && phases.type() == CV_32S && phases.size() == bgr.size());
  CharacterRegions out;
  double max_phase = 0;
  cv::minMaxLoc(phases, nullptr, &max_phase);
  label_regions(phases, static_cast<int>(max_phase), out);
  const int n = static_cast<int>(out.info.size());
  const FrameContact contact = frame_contact(phases, out.components, n, static_cast<int>(max_phase));
  out.background_phase = static_cast<int>(
      std::max_element(contact.phase.begin(), contact.phase.end()) - contact.phase.begin());
  const cv::Mat lab = to_lab(bgr);
  const RegionGraph graph = region_graph(lab, out);
  const std::vector<double> wbg =
      mark_background(boundary_connectivity(graph, out.info, contact.region), contact.region, out);
  const double best = score_regions(bgr, lab, graph, wbg, out);

  out.character = cv::Mat(bgr.size(), CV_8U, cv::Scalar(0));
  out.strict_box = box_of(out.info, choose_group(out, o.strict_select_ratio, best));
  const std::vector<int> members = choose_group(out, o.select_ratio, best);
  for (int label : members) {
    out.info[label - 1].character = true;
    out.character.setTo(255, out.components == label);
  }
  if (!members.empty()) out.box = box_of(out.info, members);
  return out;
}

}  // namespace charanim
