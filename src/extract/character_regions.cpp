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
  return first_problem(
      {check_range("regions.min_region_fraction", min_region_fraction, 0.0, 0.5),
       check_range("regions.border_clusters", border_clusters, 1, 64),
       check_range("regions.border_band", border_band, 0.001, 0.25),
       check_range("regions.colour_sigma", colour_sigma, 0.1, 500.0),
       check_range("regions.colour_weight", colour_weight, 0.0, 1.0),
       check_range("regions.saliency_weight", saliency_weight, 0.0, 1.0),
       check_range("regions.centre_sigma", centre_sigma, 0.01, 10.0),
       check_range("regions.select_ratio", select_ratio, 0.0, 1.0),
       check_range("regions.strict_select_ratio", strict_select_ratio, 0.0, 1.0),
       check_range("regions.min_score", min_score, 0.0, 1.0),
       check_range("regions.min_candidate_fraction", min_candidate_fraction, 0.0, 0.5),
       check_range("regions.link_distance", link_distance, 0.0, 0.5),
       check_range("regions.phase_contact", phase_contact, 0.0, 100.0),
       check_range("regions.side_contact", side_contact, 0.0, 100.0),
       check_range("regions.background_contact", background_contact, 0.0, 100.0),
       check_range("regions.contact_sigma", contact_sigma, 0.01, 100.0),
       check_range("regions.geodesic_sigma", geodesic_sigma, 0.1, 1000.0),
       check_range("regions.geodesic_clip", geodesic_clip, 0.0, 1000.0),
       check_range("regions.contrast_spatial_sigma", contrast_spatial_sigma, 0.01, 10.0)});
}

namespace {

constexpr double kMinClusterShare = 0.05;  // border colour clusters smaller than this are dropped

// 1 − exp(−d²/2σ²), d = Lab distance to the nearest cluster of the background colours, sampled
// from `model` (CV_8U). Clusters holding less than kMinClusterShare of the samples are dropped
// (stray pixels of the character).
cv::Mat colour_distinctness(const cv::Mat& lab, const cv::Mat& model, const CharacterRegionOptions& o) {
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
  const int k = std::min<int>(o.border_clusters, static_cast<int>(samples.size()));
  cv::Mat labels, centres;
  cv::kmeans(cv::Mat(samples).reshape(1), k, labels,
             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.5), 1,
             cv::KMEANS_PP_CENTERS, centres);
  std::vector<int> count(k, 0);
  for (int i = 0; i < labels.rows; ++i) ++count[labels.at<int>(i)];
  std::vector<cv::Vec3f> kept;
  for (int c = 0; c < k; ++c)
    if (count[c] >= kMinClusterShare * samples.size()) kept.push_back(centres.at<cv::Vec3f>(c));
  const float inv = static_cast<float>(1.0 / (2 * o.colour_sigma * o.colour_sigma));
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

}  // namespace

CharacterRegions find_character_regions(const cv::Mat& bgr, const cv::Mat& phases,
                                        const CharacterRegionOptions& o) {
  ensure_valid(o);
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && phases.type() == CV_32S && phases.size() == bgr.size());
  const int W = bgr.cols, H = bgr.rows;
  CharacterRegions out;

  // 1. Connected regions of equal phase.
  double max_phase = 0;
  cv::minMaxLoc(phases, nullptr, &max_phase);
  out.components = cv::Mat(bgr.size(), CV_32S, cv::Scalar(0));
  int next_label = 1;
  const double min_area = o.min_region_fraction * static_cast<double>(bgr.total());
  for (int k = 0; k <= static_cast<int>(max_phase); ++k) {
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
  const int n = next_label - 1;

  // Boundary connectivity per region, BndCon = (frame pixels) / sqrt(area) (Zhu, Liang, Wei &
  // Sun 2014), bottom frame pixels counting `bottom_weight`; and the phase dominating the frame.
  constexpr double bottom_weight = 0.3;
  std::vector<double> contact(n + 1, 0.0);
  std::vector<cv::Vec3d> side_contact(n + 1, cv::Vec3d(0, 0, 0));  // top, left, right frame pixels
  std::vector<double> phase_frame(static_cast<int>(max_phase) + 1, 0.0);
  for (int y = 0; y < H; ++y) {
    const int* c = out.components.ptr<int>(y);
    for (int x = 0; x < W; ++x) {
      const bool side = x == 0 || x == W - 1 || y == 0;
      if (!side && y != H - 1) continue;
      phase_frame[phases.at<int>(y, x)] += side ? 1.0 : bottom_weight;
      contact[c[x]] += side ? 1.0 : bottom_weight;
      if (y == 0) side_contact[c[x]][0] += 1.0;
      if (x == 0) side_contact[c[x]][1] += 1.0;
      if (x == W - 1) side_contact[c[x]][2] += 1.0;
    }
  }
  out.background_phase = static_cast<int>(
      std::max_element(phase_frame.begin(), phase_frame.end()) - phase_frame.begin());

  // Region graph: mean Lab colour, centroid and adjacency of the regions.
  const cv::Mat lab = to_lab(bgr);
  std::vector<cv::Vec3d> colour(n + 1, cv::Vec3d(0, 0, 0));
  std::vector<cv::Point2d> centroid(n + 1, cv::Point2d(0, 0));
  std::vector<std::vector<std::uint8_t>> adjacent(n + 1, std::vector<std::uint8_t>(n + 1, 0));
  for (int y = 0; y < H; ++y) {
    const int* c = out.components.ptr<int>(y);
    const int* down = out.components.ptr<int>(std::min(y + 1, H - 1));
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    for (int x = 0; x < W; ++x) {
      colour[c[x]] += cv::Vec3d(p[x][0], p[x][1], p[x][2]);
      centroid[c[x]] += cv::Point2d(x, y);
      if (c[x] == 0) continue;
      if (x + 1 < W && c[x + 1] != 0 && c[x + 1] != c[x]) adjacent[c[x]][c[x + 1]] = adjacent[c[x + 1]][c[x]] = 1;
      if (down[x] != 0 && down[x] != c[x]) adjacent[c[x]][down[x]] = adjacent[down[x]][c[x]] = 1;
    }
  }
  for (const RegionInfo& r : out.info) {
    colour[r.label] /= static_cast<double>(r.area);
    centroid[r.label] *= 1.0 / r.area;
  }
  auto colour_distance = [&](int a, int b) { return cv::norm(colour[a] - colour[b]); };

  // 2. Boundary connectivity through the region graph (Zhu et al. 2014, Eq. 2–4): geodesic colour
  // distances between regions, a soft spanning area and frame length per region.
  std::vector<double> bndcon(n + 1, 0.0);
  {
    const double s2 = 2.0 * o.geodesic_sigma * o.geodesic_sigma;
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
          if (!adjacent[u][v] || done[v]) continue;
          double w = colour_distance(u, v);
          if (w < o.geodesic_clip) w = 0;  // Zhu et al.: small colour steps are free
          dist[v] = std::min(dist[v], dist[u] + w);
        }
      }
      double span = 0, len = 0;
      for (int q = 1; q <= n; ++q) {
        if (dist[q] >= 1e29) continue;
        const double k = std::exp(-dist[q] * dist[q] / s2);
        span += k * out.info[q - 1].area;
        len += k * contact[q];
      }
      bndcon[src] = len / std::sqrt(std::max(1.0, span));
    }
  }

  // Background: the border's phase where it touches the frame, and every region strongly
  // connected to the frame.
  out.background = cv::Mat(bgr.size(), CV_8U, cv::Scalar(0));
  std::vector<double> wbg(n + 1, 0.0);
  for (RegionInfo& r : out.info) {
    r.border_contact = bndcon[r.label];
    const double direct = contact[r.label] / std::sqrt(static_cast<double>(r.area));
    int sides = 0;  // sides of the frame (top, left, right) the region runs along
    for (int k = 0; k < 3; ++k) sides += side_contact[r.label][k] / std::sqrt(static_cast<double>(r.area)) > o.side_contact;
    r.background = (r.phase == out.background_phase && direct > o.phase_contact) ||
                   (o.side_contact > 0 && sides >= 2) || r.border_contact > o.background_contact;
    const double b = r.border_contact / o.contact_sigma;
    wbg[r.label] = r.background ? 1.0 : 1.0 - std::exp(-0.5 * b * b);
    if (r.background) out.background.setTo(255, out.components == r.label);
  }
  cv::Mat model = out.background.clone();
  const int band = std::max(2, static_cast<int>(std::lround(o.border_band * std::min(W, H))));
  model(cv::Rect(0, 0, W, band)).setTo(255);
  model(cv::Rect(0, 0, band, H)).setTo(255);
  model(cv::Rect(W - band, 0, band, H)).setTo(255);

  // 3. Per-pixel prior and region scores.
  const cv::Mat distinct = colour_distinctness(lab, model, o);
  const cv::Mat sal = saliency_map(bgr);
  const cv::Mat centre = centre_prior(bgr.size(), o.centre_sigma);
  out.prior = (o.colour_weight * distinct + o.saliency_weight * sal) / std::max(1e-9, o.colour_weight + o.saliency_weight);
  std::vector<double> sum_prior(n + 1, 0.0), sum_centre(n + 1, 0.0);
  for (int y = 0; y < H; ++y) {
    const int* c = out.components.ptr<int>(y);
    const float* p = out.prior.ptr<float>(y);
    const float* q = centre.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      sum_prior[c[x]] += p[x];
      sum_centre[c[x]] += q[x];
    }
  }
  // Background-weighted contrast (Zhu et al. 2014, Eq. 5): colour distance to the regions
  // around, weighted by their background probability and spatial closeness.
  std::vector<double> contrast(n + 1, 0.0);
  double max_contrast = 1e-9;
  {
    const double diag2 = static_cast<double>(W) * W + static_cast<double>(H) * H;
    const double ss = 2.0 * o.contrast_spatial_sigma * o.contrast_spatial_sigma * diag2;
    for (const RegionInfo& r : out.info) {
      double c = 0, wsum = 0;
      for (const RegionInfo& q : out.info) {
        if (q.label == r.label) continue;
        const cv::Point2d d = centroid[r.label] - centroid[q.label];
        const double ws = std::exp(-(d.x * d.x + d.y * d.y) / ss) * q.area;
        c += colour_distance(r.label, q.label) * ws * wbg[q.label];
        wsum += ws;
      }
      contrast[r.label] = wsum > 0 ? c / wsum : 0;
      max_contrast = std::max(max_contrast, contrast[r.label]);
    }
  }
  double best = 0;
  for (RegionInfo& r : out.info) {
    if (r.background) continue;
    const double mean_prior = sum_prior[r.label] / r.area;
    const double mean_centre = sum_centre[r.label] / r.area;
    const double appearance = 0.5 * mean_prior + 0.5 * contrast[r.label] / max_contrast;
    r.score = appearance * (0.5 + 0.5 * mean_centre) * (1.0 - wbg[r.label]);
    best = std::max(best, r.score);
  }

  // 4. Candidates, linked into groups; the best group is the character.
  const int link = std::max(1, static_cast<int>(std::lround(o.link_distance * std::max(W, H))));
  const cv::Mat link_kernel =
      cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * link + 1, 2 * link + 1));
  std::vector<int> group_of(n + 1, 0);
  // The labels of the best group among the regions scoring at least `ratio` × the best score.
  auto choose_group = [&](double ratio) {
    cv::Mat candidates(bgr.size(), CV_8U, cv::Scalar(0));
    std::vector<int> candidate_labels;
    for (const RegionInfo& r : out.info) {
      if (r.background || r.score < o.min_score || r.score < ratio * best) continue;
      if (r.area < o.min_candidate_fraction * static_cast<double>(bgr.total())) continue;
      candidates.setTo(255, out.components == r.label);
      candidate_labels.push_back(r.label);
    }
    if (candidate_labels.empty()) return candidate_labels;
    cv::Mat linked, groups;
    cv::dilate(candidates, linked, link_kernel);
    const int ng = cv::connectedComponents(linked, groups, 8, CV_32S);
    std::vector<double> group_mass(ng, 0.0);
    for (int label : candidate_labels) {
      const RegionInfo& r = out.info[label - 1];
      // Any pixel of the region gives its group (the dilation keeps a region inside one group).
      std::vector<cv::Point> pts;
      cv::findNonZero(out.components(r.box) == label, pts);
      group_of[label] = groups.at<int>(pts.front() + r.box.tl());
      group_mass[group_of[label]] +=
          r.score * r.area;  // prefers the large, central, distinct group
    }
    const int chosen = static_cast<int>(std::max_element(group_mass.begin(), group_mass.end()) -
                                        group_mass.begin());
    std::vector<int> members;
    for (int label : candidate_labels)
      if (group_of[label] == chosen) members.push_back(label);
    return members;
  };
  auto box_of = [&](const std::vector<int>& labels) {
    cv::Rect box;
    for (int label : labels)
      box = box.area() ? box | out.info[label - 1].box : out.info[label - 1].box;
    return box;
  };
  out.character = cv::Mat(bgr.size(), CV_8U, cv::Scalar(0));
  const std::vector<int> strict = choose_group(o.strict_select_ratio);
  out.strict_box = box_of(strict);
  const std::vector<int> members = choose_group(o.select_ratio);
  if (members.empty()) return out;
  for (int label : members) {
    out.info[label - 1].character = true;
    out.character.setTo(255, out.components == label);
  }
  std::vector<cv::Point> pts;
  cv::findNonZero(out.character, pts);
  if (!pts.empty()) out.box = cv::boundingRect(pts);
  return out;
}

}  // namespace charanim
