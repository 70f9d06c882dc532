#include "charanim/extract/extract.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/image.hpp"
#include "charanim/core/options.hpp"
#include "charanim/core/random.hpp"
#include "charanim/extract/edge_proposals.hpp"
#include "charanim/extract/grabcut_solve.hpp"

namespace charanim {

std::optional<std::string> ExtractOptions::validate() const {
  if (auto p = first_problem({check_range("working_size", working_size, 64, 4096),
                              check_range("region_size", region_size, 32, 2048),
                              check_range("split_depth", split_depth, 1, 4),
                              check_range("choice_size", choice_size, 32, 1024),
                              chan_vese.validate(), regions.validate(), grabcut.validate(),
                              soft.validate(), proposals.validate()}))
    return p;
  if (hint_rect && (hint_rect->width <= 0 || hint_rect->height <= 0 || hint_rect->x < 0 || hint_rect->y < 0))
    return std::string("the rectangle must have x, y ≥ 0 and a positive width and height");
  if (hint_rect && (hint_rect->width > INT_MAX - hint_rect->x || hint_rect->height > INT_MAX - hint_rect->y))
    return std::string("the rectangle is too large (x + width and y + height must fit in int)");
  if (!hint_mask.empty() && hint_mask.type() != CV_8UC1) return std::string("the mask must be 8-bit grey");
  if (hint_rect && !hint_mask.empty()) return std::string("give either a mask or a rectangle, not both");
  return std::nullopt;
}

cv::Rect parse_rect(const std::string& text) {
  std::istringstream s(text);
  int v[4];
  char comma = 0;
  bool ok = static_cast<bool>(s >> v[0]);
  for (int i = 1; ok && i < 4; ++i) ok = (s >> comma) && comma == ',' && (s >> v[i]);
  std::string rest;
  if (!ok || (s >> rest)) {
    throw Error(ErrorCode::usage, "--rect must be x,y,w,h (four integers), got '" + text + "'");
  }
  if (v[0] < 0 || v[1] < 0 || v[2] <= 0 || v[3] <= 0) {
    throw Error(ErrorCode::usage, "--rect needs x, y ≥ 0 and a positive width and height, got '" + text + "'");
  }
  if (v[2] > INT_MAX - v[0] || v[3] > INT_MAX - v[1]) {  // x + w and y + h must be ints
    throw Error(ErrorCode::usage, "--rect is too large, got '" + text + "'");
  }
  return {v[0], v[1], v[2], v[3]};
}

namespace {

constexpr double kBoxPadding = 0.03;  // padding of a character box, share of the long side
constexpr int kChoiceStartStep = 1;   // the quick passes' k-means on every pixel: the box choice hangs on them
constexpr double kBlankStddev = 2.0;  // a picture whose colours vary less than this (0–255) is blank
constexpr double kProposalPadding = 0.10;  // a proposal is padded by this share of the long side
// A proposal counts this much less than its box_score: a box around a part of the character (a
// coat without the head) can score about as well as the box around all of it.
constexpr double kProposalMargin = 0.015;
// A person's box from a face box (dlib's: brows to chin): this × the face's width each side of
// its centre (shoulders are about three head widths across, the arms beside them) and this × its
// height above it (forehead and hair); the body runs to the picture's bottom.
constexpr double kPersonHalfWidth = 2.2;
constexpr double kHairAbove = 0.8;
// The face's core, an ellipse of these × the face box's width and height about its centre (eyes,
// nose, mouth, cheeks), is the character for certain.
constexpr double kFaceCoreWidth = 0.6;
constexpr double kFaceCoreHeight = 0.7;
// The chest of an upright person: this × the face's width each side of its centre, from this ×
// its height under the chin, this × its height tall.
constexpr double kChestHalfWidth = 0.4;
constexpr double kChestBelow = 0.6;
constexpr double kChestHeight = 0.8;

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

cv::Rect bounding_box(const cv::Mat& alpha) {
  std::vector<cv::Point> points;
  cv::findNonZero(alpha >= 128, points);
  return points.empty() ? cv::Rect() : cv::boundingRect(points);
}

Matte from_alpha(const Image& image) {
  Matte m;
  m.alpha = image.alpha.clone();
  m.box = bounding_box(m.alpha);
  m.source = "alpha-channel";
  return m;
}

cv::Mat resized(const cv::Mat& bgr, double scale) {
  if (scale >= 1.0) return bgr.clone();
  cv::Mat out;
  cv::resize(bgr, out, cv::Size(std::max(1, static_cast<int>(std::lround(bgr.cols * scale))),
                                std::max(1, static_cast<int>(std::lround(bgr.rows * scale)))),
             0, 0, cv::INTER_AREA);
  return out;
}

// Chan–Vese data: Lab scaled to about [0,1] per channel, lightly smoothed against texture.
cv::Mat chan_vese_data(const cv::Mat& bgr) {
  cv::Mat lab = to_lab(bgr);
  std::vector<cv::Mat> ch;
  cv::split(lab, ch);
  ch[0] *= 1.0 / 100.0;
  ch[1] = (ch[1] + 128.0) * (1.0 / 255.0);
  ch[2] = (ch[2] + 128.0) * (1.0 / 255.0);
  cv::merge(ch, lab);
  cv::GaussianBlur(lab, lab, cv::Size(0, 0), 1.0);
  return lab;
}

cv::Rect scale_rect(const cv::Rect& r, double s, cv::Size bound) {
  const int x0 = static_cast<int>(std::floor(r.x * s)), y0 = static_cast<int>(std::floor(r.y * s));
  const int x1 = static_cast<int>(std::ceil((r.x + r.width) * s)), y1 = static_cast<int>(std::ceil((r.y + r.height) * s));
  return cv::Rect(x0, y0, x1 - x0, y1 - y0) & cv::Rect(0, 0, bound.width, bound.height);
}

cv::Rect padded(const cv::Rect& r, int pad, cv::Size bound) {
  return cv::Rect(r.x - pad, r.y - pad, r.width + 2 * pad, r.height + 2 * pad) &
         cv::Rect(0, 0, bound.width, bound.height);
}

cv::Mat nearest(const cv::Mat& m, cv::Size size) {
  if (m.empty()) return cv::Mat();
  cv::Mat out;
  cv::resize(m, out, size, 0, 0, cv::INTER_NEAREST);
  return out;
}

// How well a hard matte `fg` (CV_8U, 0/255) of `bgr` reads as the whole character in front of
// a background, from the quick GrabCut in `box`, higher is better. Four penalties, each a share
// in [0, 1]:
//  - the overlap of the two sides' colour distributions (histogram intersection, 8 bins per
//    channel: 0 = no colour in common, 1 = the same distribution);
//  - the share of the picture's frame the character covers, its bottom side at half weight (a
//    character is framed by background; a matte that runs along the frame has taken the
//    background in, though a subject is often cut off by the bottom edge);
//  - the share of the picture left outside the matte in colours the frame does not have, and
//    either the matte has too or that lie next to the matte (within kNearShare of the long
//    side): a part of the character was left out, a matte of half of it. Colours of neither
//    the frame nor the matte, away from the matte, do not count: the bulk of a second distinct
//    thing in the picture (a lit rock face behind the character) is not the character's
//    missing half, but a head in colours of its own, cut off just above the shoulders, is.
//  - the share of the box's sides inside the picture that the character runs along, at three
//    quarters weight (the box cut the character).
double box_score(const cv::Mat& bgr, const cv::Mat& fg, const cv::Rect& box) {
  constexpr double kRareShare = 0.002;  // a colour bin holding less than this share is absent
  constexpr double kMinCharacterShare = 0.05;  // a matte smaller than this share of the picture
  constexpr double kNearShare = 0.05;          // "next to the matte", share of the long side
  const int W = bgr.cols, H = bgr.rows;
  const int band = std::max(1, static_cast<int>(std::lround(0.03 * std::min(W, H))));
  std::vector<double> in(512, 0.0), out(512, 0.0), out_near(512, 0.0), frame_colours(512, 0.0);
  double n_in = 0, n_out = 0, n_band = 0;
  // Within this distance of the matte, left-out pixels count whatever their colour.
  const int near_radius = std::max(1, static_cast<int>(std::lround(kNearShare * std::max(W, H))));
  cv::Mat near;
  cv::dilate(
      fg, near,
      cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * near_radius + 1, 2 * near_radius + 1}));
  auto bin_of = [](const cv::Vec3b& c) { return (c[0] >> 5) * 64 + (c[1] >> 5) * 8 + (c[2] >> 5); };
  for (int y = 0; y < H; ++y) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    const std::uint8_t* m = fg.ptr<std::uint8_t>(y);
    const std::uint8_t* nr = near.ptr<std::uint8_t>(y);
    for (int x = 0; x < W; ++x) {
      const int bin = bin_of(p[x]);
      if (m[x]) {
        in[bin] += 1;
        n_in += 1;
      } else {
        out[bin] += 1;
        n_out += 1;
        if (nr[x]) out_near[bin] += 1;
      }
      if (x < band || y < band || x >= W - band || y >= H - band) {
        frame_colours[bin] += 1;
        n_band += 1;
      }
    }
  }
  // A speck is not a character (and its few colours would overlap nothing); at a smaller
  // minimum a patch of one colour (a shirt, a cushion) can win.
  if (n_in < kMinCharacterShare * W * H || n_out == 0)
    return -std::numeric_limits<double>::infinity();
  double overlap = 0, left_out = 0;
  for (int k = 0; k < 512; ++k) {
    overlap += std::min(in[k] / n_in, out[k] / n_out);
    if (frame_colours[k] < kRareShare * n_band)
      left_out += in[k] >= kRareShare * n_in ? out[k] : out_near[k];
  }
  // A subject cut off by the picture's bottom edge (a bust, a toy on a table, a figure from the
  // knees up) is common, a background that stops at the bottom edge too: contact with the
  // bottom side costs half as much as with the other three.
  constexpr double kBottomFrameWeight = 0.5;
  // A matte that runs along a side of its box may have been cut by it, or may only meet it where
  // the box is tight (the box open at the bottom meets a bust's shoulders on its sides): three
  // quarters weight, between leaving such mattes out (1) and keeping a box that cut a dark shirt
  // off (0.5).
  constexpr double kBoxCutWeight = 0.75;
  double frame = 0;
  for (int x = 0; x < W; ++x)
    frame +=
        (fg.at<std::uint8_t>(0, x) > 0) + kBottomFrameWeight * (fg.at<std::uint8_t>(H - 1, x) > 0);
  for (int y = 0; y < H; ++y)
    frame += (fg.at<std::uint8_t>(y, 0) > 0) + (fg.at<std::uint8_t>(y, W - 1) > 0);
  // The box's own sides, where they lie inside the picture: GrabCut cannot reach past them, so
  // a character that runs along them has been cut by the box (an arm, a shirt left outside).
  double cut = 0, sides = 0;
  auto side = [&](cv::Point a, cv::Point step, int n) {
    for (int k = 0; k < n; ++k, a += step) {
      if (a.x <= 0 || a.y <= 0 || a.x >= W - 1 || a.y >= H - 1) continue;  // on the frame
      sides += 1;
      cut += fg.at<std::uint8_t>(a) > 0;
    }
  };
  const int x0 = box.x, y0 = box.y, x1 = box.x + box.width - 1, y1 = box.y + box.height - 1;
  side({x0, y0}, {1, 0}, box.width);
  side({x0, y1}, {1, 0}, box.width);
  side({x0, y0}, {0, 1}, box.height);
  side({x1, y0}, {0, 1}, box.height);
  const double box_cut = sides > 0 ? cut / sides : 0.0;
  return -overlap - frame / (2.0 * (W + H)) - left_out / (n_in + n_out) - kBoxCutWeight * box_cut;
}

// A box inset by `margin` (share of each side) from the frame of `size`; with `open_bottom`, its
// bottom side is the frame's.
cv::Rect centred_box(cv::Size size, double margin, bool open_bottom = false) {
  const int mx = static_cast<int>(std::lround(margin * size.width));
  const int my = static_cast<int>(std::lround(margin * size.height));
  return cv::Rect(mx, my, size.width - 2 * mx, size.height - (open_bottom ? 1 : 2) * my);
}

// GrabCut's first pass alone (from the box, `iterations`) on a small copy, its k-means started on
// every pixel; empty when it keeps nothing.
cv::Mat quick_grabcut(const cv::Mat& bgr, const cv::Rect& box, int iterations, std::uint64_t seed,
                      const GrabCutPairs* pairs = nullptr) {
  SeededRng rng(seed);  // each call from the same seed: results do not depend on call order
  GrabCutInput quick;
  quick.bgr = bgr;
  quick.box = box;
  quick.pairs = pairs;
  quick.start_step = kChoiceStartStep;
  quick.first_pass_only = true;
  GrabCutRefineOptions o;
  o.rect_iterations = iterations;
  o.hole_fraction = 0;  // the box choice scores GrabCut's own result; the final pass fills holes
  try {
    return grabcut_refine(quick, o);
  } catch (const Error&) {
    return cv::Mat();
  }
}

// One candidate box and its quick GrabCut (at choice_size), scored by box_score.
struct Candidate {
  cv::Rect box;
  cv::Mat fg;  // 0/255, empty when GrabCut kept nothing
  double score = -std::numeric_limits<double>::infinity();
};

Candidate try_box(const cv::Mat& bgr, const GrabCutPairs& pairs, const cv::Rect& box,
                  int iterations, std::uint64_t seed) {
  Candidate c;
  c.box = box & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (c.box.width < 4 || c.box.height < 4) return c;
  c.fg = quick_grabcut(bgr, c.box, iterations, seed, &pairs);  // same seed for all: order-independent
  if (!c.fg.empty()) c.score = box_score(bgr, c.fg, c.box);
  return c;
}

// Runs the jobs side by side on OpenCV's thread pool (cv::parallel_for_, one stripe each; a single
// thread runs them in order) and rethrows the first failure once all are done. Each job writes
// only its own results, so they do not depend on the number of threads.
void run_side_by_side(const std::vector<std::function<void()>>& jobs) {
  std::vector<std::exception_ptr> failure(jobs.size());
  cv::parallel_for_(
      cv::Range(0, static_cast<int>(jobs.size())),
      [&](const cv::Range& range) {
        for (int i = range.start; i < range.end; ++i) {
          try {
            jobs[static_cast<std::size_t>(i)]();
          } catch (...) {
            failure[static_cast<std::size_t>(i)] = std::current_exception();
          }
        }
      },
      static_cast<double>(jobs.size()));
  for (const std::exception_ptr& f : failure)
    if (f) std::rethrow_exception(f);
}

// The picture at the sizes the stage works at, and the scales from full size (≤ 1).
struct Sizes {
  cv::Size full;
  double rs = 1, cs = 1, ws = 1;  // region_size, choice_size, working_size
  cv::Mat small;                  // at region_size: Chan–Vese and the regions
  cv::Mat quick;                  // at choice_size: the quick passes (empty with a --mask)
  cv::Mat working;                // at working_size: the final GrabCut
  int qpad = 1, pad = 2;          // the box padding at choice and at working size
};

Sizes picture_sizes(const Image& image, const ExtractOptions& o) {
  Sizes z;
  z.full = image.size();
  const int long_side = std::max(z.full.width, z.full.height);
  auto scale = [&](int size) { return std::min(1.0, static_cast<double>(size) / long_side); };
  z.rs = scale(o.region_size);
  z.cs = scale(o.choice_size);
  z.ws = scale(o.working_size);
  z.small = resized(image.bgr, z.rs);
  // The quick passes: for the box choice, or for the first pass on its own (not with a --mask,
  // which needs neither).
  if (o.hint_mask.empty()) z.quick = resized(image.bgr, z.cs);
  z.working = resized(image.bgr, z.ws);
  const cv::Size q = z.quick.size(), w = z.working.size();
  z.qpad = std::max(1, static_cast<int>(std::lround(kBoxPadding * std::max(q.width, q.height))));
  z.pad = std::max(2, static_cast<int>(std::lround(kBoxPadding * std::max(w.width, w.height))));
  return z;
}

// The Chan–Vese phases that hold at least one pixel (a phase too small or too plain to split
// leaves its other half empty).
int phases_used(const cv::Mat& phases) {
  double hi = 0;
  cv::minMaxLoc(phases, nullptr, &hi);
  std::vector<bool> seen(static_cast<std::size_t>(hi) + 1, false);
  for (int y = 0; y < phases.rows; ++y) {
    const int* p = phases.ptr<int>(y);
    for (int x = 0; x < phases.cols; ++x) seen[static_cast<std::size_t>(p[x])] = true;
  }
  return static_cast<int>(std::count(seen.begin(), seen.end(), true));
}

// 1–2. Chan–Vese regions at region_size and the character among them.
struct FoundRegions {
  CharacterRegions regions;
  int phases = 0;  // Chan–Vese phases used
};

FoundRegions find_regions(const cv::Mat& small, const ExtractOptions& o) {
  FoundRegions found;
  const cv::Mat phases = chan_vese_phases(chan_vese_data(small), o.chan_vese, o.split_depth);
  found.phases = phases_used(phases);
  found.regions = find_character_regions(small, phases, o.regions);
  return found;
}

// The candidate boxes, in the order that breaks ties of box_score.
enum : std::size_t {
  kCentred,        // 3 % in from the frame
  kInner,          // 15 % in from the frame
  kStrictRegions,  // the stricter regions' box
  kOpenBottom,     // 3 % in from the frame, its bottom side the frame's
  kFace,           // the person's box grown from the face
  kFirstProposal   // the edge-box proposals, best first
};

// Which kind of box candidate `i` is, as the report names it.
std::string kind_of(std::size_t i) {
  if (i >= kFirstProposal) return "edge-box";
  if (i == kFace) return "face";
  return i == kStrictRegions ? "strict-regions" : i == kOpenBottom ? "open-bottom" : "centred";
}

// The best candidate by box_score, a proposal's less kProposalMargin, the earlier one on ties.
std::size_t best_candidate(const std::vector<Candidate>& candidates) {
  auto rank = [&](std::size_t i) {
    return candidates[i].score - (i >= kFirstProposal ? kProposalMargin : 0.0);
  };
  std::size_t best = 0;
  for (std::size_t i = 1; i < candidates.size(); ++i)
    if (rank(i) > rank(best)) best = i;
  return best;
}

using BoxJob = std::pair<std::size_t, cv::Rect>;  // candidate index, box at choice_size

// A person's box grown from a face box (both at the same scale), within `frame`: the hair above
// the face, the shoulders and arms beside it, the body below it to the picture's bottom.
cv::Rect person_box(const cv::Rect2d& face, const cv::Rect& frame) {
  const double cx = face.x + face.width / 2;
  const cv::Point tl(static_cast<int>(std::lround(cx - kPersonHalfWidth * face.width)),
                     static_cast<int>(std::lround(face.y - kHairAbove * face.height)));
  const cv::Point br(static_cast<int>(std::lround(cx + kPersonHalfWidth * face.width)), frame.br().y);
  return cv::Rect(tl, br) & frame;
}

// The boxes of the frame, tried while the regions are found.
std::vector<BoxJob> frame_boxes(cv::Size q) {
  return {{kCentred, centred_box(q, 0.03)},
          {kOpenBottom, centred_box(q, 0.03, true)},
          {kInner, centred_box(q, 0.15)}};
}

// The boxes known once the regions are: the stricter regions', the face's and the edge-box
// proposals'.
std::vector<BoxJob> region_boxes(const CharacterRegions& regions,
                                 const std::vector<cv::Rect>& proposals,
                                 const std::optional<cv::Rect2d>& face, const Sizes& z) {
  const cv::Size q = z.quick.size();
  std::vector<BoxJob> boxes;
  if (face) {
    const cv::Rect2d f(face->x * z.cs, face->y * z.cs, face->width * z.cs, face->height * z.cs);
    boxes.emplace_back(kFace, person_box(f, centred_box(q, 0.03, true)));
  }
  if (regions.strict_box.area() > 0)
    boxes.emplace_back(kStrictRegions,
                       padded(scale_rect(regions.strict_box, z.cs / z.rs, q), z.qpad, q));
  const int ppad = static_cast<int>(std::lround(kProposalPadding * std::max(q.width, q.height)));
  for (std::size_t i = 0; i < proposals.size(); ++i)
    boxes.emplace_back(kFirstProposal + i, padded(proposals[i], ppad, q));
  return boxes;
}

// Jobs that score `boxes` into `candidates`.
void add_box_jobs(const std::vector<BoxJob>& boxes, const cv::Mat& quick,
                  const GrabCutPairs& pairs, const ExtractOptions& o,
                  std::vector<Candidate>& candidates, std::vector<std::function<void()>>& jobs) {
  for (const BoxJob& b : boxes)
    jobs.emplace_back([&quick, &pairs, &o, &candidates, b] {
      candidates[b.first] = try_box(quick, pairs, b.second, o.grabcut.rect_iterations, o.seed);
    });
}

std::optional<cv::Rect2d> first_face(const FaceBoxes& faces) {
  if (!faces) return std::nullopt;
  const std::vector<cv::Rect2d> boxes = faces();
  if (boxes.empty()) return std::nullopt;
  return boxes.front();
}

// What a face found in the picture makes certain of the person, at `scale`: the face's core (an
// ellipse in `core`'s rectangle) and the chest under the chin (`chest`), both within `frame`.
struct PersonCore {
  cv::Rect2d core, chest;
};

PersonCore person_core(const cv::Rect2d& face, double scale, cv::Size frame) {
  const cv::Rect2d f(face.x * scale, face.y * scale, face.width * scale, face.height * scale);
  const double cx = f.x + f.width / 2, cy = f.y + f.height / 2;
  const double hx = kFaceCoreWidth * f.width / 2, hy = kFaceCoreHeight * f.height / 2;
  const cv::Rect2d inside(0, 0, frame.width, frame.height);
  PersonCore p;
  p.core = cv::Rect2d(cx - hx, cy - hy, 2 * hx, 2 * hy) & inside;
  p.chest = cv::Rect2d(cx - kChestHalfWidth * f.width, f.br().y + kChestBelow * f.height,
                       2 * kChestHalfWidth * f.width, kChestHeight * f.height) & inside;
  return p;
}

bool holds(const cv::Rect2d& box, const cv::Rect2d& part) {
  return part.area() <= 0 || (box & part).area() >= part.area() - 1e-9;
}

// A face found in the picture is the character's, and so is the chest under it: a box that cuts
// either off is no candidate.
void drop_boxes_that_cut(const cv::Rect2d& face, double scale, cv::Size frame,
                         std::vector<Candidate>& candidates) {
  const PersonCore p = person_core(face, scale, frame);
  for (Candidate& k : candidates)
    if (k.box.area() > 0 && !(holds(k.box, p.core) && holds(k.box, p.chest)))
      k.score = -std::numeric_limits<double>::infinity();
}

// Steps 1–2 with the box choice beside them: the regions (and the proposals) on one thread, the
// frame's boxes on the others; then the boxes the regions give. `candidates` stays empty when no
// box choice runs.
FoundRegions regions_and_boxes(const Sizes& z, const ExtractOptions& o, bool choosing,
                               const FaceBoxes& faces, std::optional<cv::Rect2d>& face,
                               std::vector<Candidate>& candidates) {
  const std::optional<GrabCutPairs> pairs =  // shared by all the quick passes
      choosing ? std::optional<GrabCutPairs>(std::in_place, z.quick) : std::nullopt;
  if (choosing) candidates.resize(kFirstProposal + static_cast<std::size_t>(o.proposals.count));
  FoundRegions found;
  std::vector<cv::Rect> proposals;
  std::vector<std::function<void()>> jobs{[&] {
    SeededRng rng(o.seed);  // this job's thread: k-means of the region choice
    found = find_regions(z.small, o);
    if (choosing && found.regions.box.area() > 0)
      proposals = edge_box_proposals(z.quick, o.proposals);
  }};
  if (choosing) add_box_jobs(frame_boxes(z.quick.size()), z.quick, *pairs, o, candidates, jobs);
  run_side_by_side(jobs);
  face = first_face(faces);  // found meanwhile by the caller
  if (choosing && found.regions.box.area() > 0) {
    jobs.clear();
    add_box_jobs(region_boxes(found.regions, proposals, face, z), z.quick, *pairs, o, candidates,
                 jobs);
    run_side_by_side(jobs);
  }
  if (face) drop_boxes_that_cut(*face, z.cs, z.quick.size(), candidates);
  return found;
}

// The face's core and the chest under it at working size (0/255), as far as the box holds them.
cv::Mat face_core(const std::optional<cv::Rect2d>& face, const cv::Rect& box, const Sizes& z) {
  if (!face) return {};
  const PersonCore p = person_core(*face, z.ws, z.working.size());
  cv::Mat m = cv::Mat::zeros(z.working.size(), CV_8U);
  const cv::Point2f c(static_cast<float>(p.core.x + p.core.width / 2),
                      static_cast<float>(p.core.y + p.core.height / 2));
  cv::ellipse(m, cv::RotatedRect(c, cv::Size2f(p.core.size()), 0), 255, cv::FILLED);
  m(cv::Rect(p.chest)).setTo(255);
  cv::Mat outside(m.size(), CV_8U, cv::Scalar(255));
  outside(box & cv::Rect(cv::Point(), m.size())).setTo(0);
  m.setTo(0, outside);
  return m;
}

// The face's core and the chest as definite character.
void add_face_core(GrabCutInput& in, const std::optional<cv::Rect2d>& face, const Sizes& z) {
  in.certain_fg = face_core(face, in.box, z);
}

// GrabCut from the regions' box and seeds, first pass included: with no box choice, or when no
// box gave a matte worth scoring.
GrabCutInput regions_input(const CharacterRegions& regions, const Sizes& z) {
  const cv::Size w = z.working.size();
  GrabCutInput in;
  in.bgr = z.working;
  in.box = padded(scale_rect(regions.box, z.ws / z.rs, w), z.pad, w);
  in.sure_fg = nearest(regions.character, w);
  return in;
}

// The constrained pass's input when candidate `best` has won the box choice.
GrabCutInput chosen_input(const std::vector<Candidate>& candidates, std::size_t best,
                          const CharacterRegions& regions, const Sizes& z) {
  const Candidate& chosen = candidates[best];
  if (!std::isfinite(chosen.score)) return regions_input(regions, z);
  const cv::Size w = z.working.size();
  GrabCutInput in;
  in.bgr = z.working;
  // The quick GrabCut's character starts the constrained pass; the regions chosen as the
  // character are definite only inside it.
  in.coarse_fg = chosen.fg;
  in.box = padded(scale_rect(chosen.box, z.ws / z.cs, w), z.pad, w);
  // The stricter regions' box may leave out a part of the character that the looser one
  // holds; GrabCut may take it back inside the looser box.
  if (best == kStrictRegions) in.box |= padded(scale_rect(regions.box, z.ws / z.rs, w), z.pad, w);
  in.sure_fg = nearest(chosen.fg, w) & nearest(regions.character, w);
  return in;
}

// The winner of the box choice in `summary` (box_from and the candidates tried).
void report_choice(const std::vector<Candidate>& candidates, std::size_t won, const Sizes& z,
                   ExtractSummary& summary) {
  summary.box_from = std::isfinite(candidates[won].score) ? kind_of(won) : "regions";
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (candidates[i].box.area() > 0)
      summary.candidates.push_back(
          {kind_of(i), scale_rect(candidates[i].box, 1.0 / z.cs, z.full), candidates[i].score});
  summary.box_candidates = static_cast<int>(summary.candidates.size());
}

// Step 3's input: from the user's rectangle or mask, the box choice's winner, or the regions.
GrabCutInput grabcut_input(const ExtractOptions& o, const CharacterRegions& regions,
                           const std::vector<Candidate>& candidates,
                           const std::optional<cv::Rect2d>& face, const Sizes& z, Matte& matte) {
  const cv::Size w = z.working.size();
  GrabCutInput gc;
  gc.bgr = z.working;
  if (o.hint_rect) {
    gc.box = scale_rect(*o.hint_rect & cv::Rect(cv::Point(), z.full), z.ws, w);
    cv::Mat inside(w, CV_8U, cv::Scalar(0));
    inside(gc.box).setTo(255);
    gc.sure_fg = nearest(regions.character, w) & inside;
    matte.source = "user-rect";
  } else if (!o.hint_mask.empty()) {
    const cv::Mat user = nearest(o.hint_mask >= 128, w);
    gc.box = padded(bounding_box(user), z.pad, w);
    gc.sure_fg = user;
    gc.sure_bg = ~user;
    matte.source = "user-mask";
    return gc;
  } else {
    if (regions.box.area() == 0) {
      throw Error(ErrorCode::nothing_to_animate,
                  "no character found: nothing in the picture stands out from its border");
    }
    matte.source = "level-set-grabcut";
    if (!candidates.empty()) {
      const std::size_t won = best_candidate(candidates);
      report_choice(candidates, won, z, matte.summary);
      GrabCutInput chosen = chosen_input(candidates, won, regions, z);
      add_face_core(chosen, face, z);
      return chosen;
    }
    gc = regions_input(regions, z);
    add_face_core(gc, face, z);
  }
  // No box choice ran: the first pass runs on its own at choice_size.
  gc.coarse_fg = quick_grabcut(z.quick, scale_rect(gc.box, z.cs / z.ws, z.quick.size()),
                               o.grabcut.rect_iterations, o.seed);
  return gc;
}

// Refuses a picture or hint the stage cannot work with (see extract_character).
void check_picture(const Image& image, const ExtractOptions& o) {
  if (image.width() < 8 || image.height() < 8) {
    throw Error(ErrorCode::nothing_to_animate, "the picture is too small to hold a character");
  }
  const cv::Size full = image.size();
  if (o.hint_rect && (*o.hint_rect & cv::Rect(cv::Point(), full)).area() == 0) {
    throw Error(ErrorCode::input, "the rectangle lies outside the picture");
  }
  if (!o.hint_mask.empty()) {
    if (o.hint_mask.size() != full) {
      std::ostringstream s;
      s << "the mask is " << o.hint_mask.cols << "x" << o.hint_mask.rows << " but the picture is "
        << full.width << "x" << full.height;
      throw Error(ErrorCode::input, s.str());
    }
    if (cv::countNonZero(o.hint_mask >= 128) == 0) {
      throw Error(ErrorCode::input, "the mask marks no pixel as the character (white = character)");
    }
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(image.bgr, mean, stddev);
  if (std::max({stddev[0], stddev[1], stddev[2]}) < kBlankStddev) {
    throw Error(ErrorCode::nothing_to_animate,
                "no character found: the picture is blank (one uniform colour)");
  }
}

// The alpha-channel shortcut: the input's own alpha is the matte.
Matte matte_from_alpha(const Image& image) {
  if (is_constant(image.alpha, 0)) {
    throw Error(ErrorCode::nothing_to_animate, "the picture is fully transparent");
  }
  Matte m = from_alpha(image);
  if (m.box.area() == 0) {
    throw Error(ErrorCode::nothing_to_animate, "no pixel of the picture is half opaque");
  }
  return m;
}

// 3. GrabCut at working_size, from the seeded generator (the jobs before may have used this
// thread's).
cv::Mat working_size_grabcut(const GrabCutInput& gc, const ExtractOptions& o) {
  SeededRng rng(o.seed);
  return grabcut_refine(gc, o.grabcut);
}

// 4. Full size: upsample, solve the band around the boundary again (band_refine), snap to the
// picture's edges and soften the boundary.
void full_size_matte(const Image& image, const cv::Mat& hard_small, const cv::Mat& certain,
                     const CharacterRegions& regions, const Sizes& z, const ExtractOptions& o,
                     Matte& matte) {
  const cv::Mat certain_full = certain.empty() ? cv::Mat() : nearest(certain, z.full);
  const cv::Mat hard =
      z.working.size() == z.full
          ? hard_small
          : band_refine(image.bgr, resize_mask(hard_small, z.full), o.grabcut, kSubsampledStart,
                        certain_full);
  matte.alpha = soft_alpha(hard, image.bgr, 1.0 / z.ws, o.soft);
  matte.box = bounding_box(matte.alpha);
  if (matte.box.area() == 0) throw Error(ErrorCode::nothing_to_animate, "no character found");
  matte.regions = nearest(regions.components, z.full);
  matte.regions.setTo(0, matte.alpha < 128);
}

}  // namespace

Matte extract_character(const Image& image, const ExtractOptions& options,
                        const FaceBoxes& faces) {
  ensure_valid(options);
  CHARANIM_ASSERT(!image.bgr.empty());
  const auto t0 = Clock::now();
  if (image.has_alpha() && !is_constant(image.alpha, 255)) {
    Matte m = matte_from_alpha(image);
    m.summary.total_ms = ms_since(t0);
    return m;
  }
  check_picture(image, options);
  SeededRng rng(options.seed);
  Matte matte;
  ExtractSummary& summary = matte.summary;
  const Sizes z = picture_sizes(image, options);
  const bool choosing = !options.hint_rect && options.hint_mask.empty() && options.choose_box;

  std::optional<cv::Rect2d> face;
  std::vector<Candidate> candidates;
  const FoundRegions found = regions_and_boxes(z, options, choosing, faces, face, candidates);
  const CharacterRegions& regions = found.regions;
  summary.phases = found.phases;
  summary.regions = static_cast<int>(regions.info.size());
  for (const RegionInfo& r : regions.info) summary.character_regions += r.character ? 1 : 0;
  summary.regions_ms = ms_since(t0);

  const auto t1 = Clock::now();
  const GrabCutInput gc = grabcut_input(options, regions, candidates, face, z, matte);
  summary.working_box = scale_rect(gc.box, 1.0 / z.ws, z.full);
  const cv::Mat hard_small = working_size_grabcut(gc, options);
  summary.grabcut_ms = ms_since(t1);

  const auto t2 = Clock::now();
  full_size_matte(image, hard_small, gc.certain_fg, regions, z, options, matte);
  summary.refine_ms = ms_since(t2);
  summary.total_ms = ms_since(t0);
  return matte;
}

}  // namespace charanim
