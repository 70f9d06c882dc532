#include "charanim/extract/extract.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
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
                              check_range("box_padding", box_padding, 0.0, 0.5),
                              check_range("choice_size", choice_size, 32, 1024),
                              check_range("choice_start_step", choice_start_step, 1, 64),
                              check_range("uniform_stddev", uniform_stddev, 0.0, 128.0),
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
  // A speck is not a character (and its few colours would overlap nothing). Measured on
  // masks/ and composites/ with the stricter regions' box among the candidates: a minimum of 1 %
  // lets a patch of one colour (a shirt, a cushion) win; 3 % and 8 % are each worse than 5 % on
  // masks/.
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
  // quarters weight. Mean IoU on masks/ (its single-subject pictures) and composites/, and
  // twopose/'s mean EPE (issue 6's guard, at most 2.5 px): weight 1: 0.741 (0.785) / 0.794,
  // 2.230 px; 0.75: 0.755 (0.801) / 0.794, 2.347 px; 0.5: 0.756 (0.802) / 0.809, 2.592 px
  // (the happy boy's dark shirt, along the inner box's bottom side, is left out).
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

// GrabCut's first pass alone (from the box, `iterations`) on a small copy; empty when it keeps
// nothing.
cv::Mat quick_grabcut(const cv::Mat& bgr, const cv::Rect& box, int iterations, int start_step,
                      std::uint64_t seed, const GrabCutPairs* pairs = nullptr) {
  SeededRng rng(seed);  // each call from the same seed: results do not depend on call order
  GrabCutInput quick;
  quick.bgr = bgr;
  quick.box = box;
  quick.pairs = pairs;
  GrabCutRefineOptions o;
  o.rect_iterations = iterations;
  o.start_step = start_step;
  o.constrain = false;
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
                  int iterations, int start_step, std::uint64_t seed) {
  Candidate c;
  c.box = box & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (c.box.width < 4 || c.box.height < 4) return c;
  c.fg = quick_grabcut(bgr, c.box, iterations, start_step, seed,
                       &pairs);  // same seed for all: order-independent
  if (!c.fg.empty()) c.score = box_score(bgr, c.fg, c.box);
  return c;
}

// Runs `a` and `b` side by side on two threads (cv::parallel_for_); the first exception thrown
// by either is rethrown here once both are done.
template <class A, class B> void side_by_side(A&& a, B&& b) {
  std::exception_ptr failure[2];
  cv::parallel_for_(
      cv::Range(0, 2),
      [&](const cv::Range& range) {
        for (int i = range.start; i < range.end; ++i) {
          try {
            if (i == 0) a();
            else b();
          } catch (...) {
            failure[i] = std::current_exception();
          }
        }
      },
      2);
  for (const std::exception_ptr& f : failure)
    if (f) std::rethrow_exception(f);
}

}  // namespace

Matte extract_character(const Image& image, const ExtractOptions& options) {
  ensure_valid(options);
  CHARANIM_ASSERT(!image.bgr.empty());
  const auto t0 = Clock::now();
  if (image.has_alpha() && !is_constant(image.alpha, 255)) {
    if (is_constant(image.alpha, 0)) {
      throw Error(ErrorCode::nothing_to_animate, "the picture is fully transparent");
    }
    Matte m = from_alpha(image);
    if (m.box.area() == 0) {
      throw Error(ErrorCode::nothing_to_animate, "no pixel of the picture is half opaque");
    }
    m.summary.total_ms = ms_since(t0);
    return m;
  }
  if (image.width() < 8 || image.height() < 8) {
    throw Error(ErrorCode::nothing_to_animate, "the picture is too small to hold a character");
  }
  const cv::Size full = image.size();
  const cv::Rect frame(0, 0, full.width, full.height);
  if (options.hint_rect && (*options.hint_rect & frame).area() == 0) {
    throw Error(ErrorCode::input, "the rectangle lies outside the picture");
  }
  if (!options.hint_mask.empty()) {
    if (options.hint_mask.size() != full) {
      std::ostringstream s;
      s << "the mask is " << options.hint_mask.cols << "x" << options.hint_mask.rows
        << " but the picture is " << full.width << "x" << full.height;
      throw Error(ErrorCode::input, s.str());
    }
    if (cv::countNonZero(options.hint_mask >= 128) == 0) {
      throw Error(ErrorCode::input, "the mask marks no pixel as the character (white = character)");
    }
  }
  {
    cv::Scalar mean, stddev;
    cv::meanStdDev(image.bgr, mean, stddev);
    if (std::max({stddev[0], stddev[1], stddev[2]}) < options.uniform_stddev) {
      throw Error(ErrorCode::nothing_to_animate,
                  "no character found: the picture is blank (one uniform colour)");
    }
  }

  SeededRng rng(options.seed);
  Matte matte;
  ExtractSummary& summary = matte.summary;
  const int long_side = std::max(full.width, full.height);

  // 1–2. Chan–Vese regions and the character among them, at region_size. With no hint, the
  // boxes GrabCut may start from are tried at choice_size at the same time: the three centred
  // boxes on one thread while the other finds the regions, then the stricter regions' box on
  // whichever thread is free.
  const double rs = std::min(1.0, static_cast<double>(options.region_size) / long_side);
  const cv::Mat small = resized(image.bgr, rs);
  const bool choosing = !options.hint_rect && options.hint_mask.empty() && options.choose_box;
  const double cs = std::min(1.0, static_cast<double>(options.choice_size) / long_side);
  // The quick passes' picture: for the box choice, or for the first pass on its own (not with a
  // --mask, which needs neither).
  const bool need_quick = choosing || (options.coarse_first_pass && options.hint_mask.empty());
  const cv::Mat quick = need_quick ? resized(image.bgr, cs) : cv::Mat();
  const cv::Size qsize = quick.size();
  // The quick passes' pair weights, shared by all of them (the box choice's only).
  const std::optional<GrabCutPairs> quick_pairs =
      choosing ? std::optional<GrabCutPairs>(std::in_place, quick) : std::nullopt;
  const int qpad = std::max(
      1, static_cast<int>(std::lround(options.box_padding * std::max(qsize.width, qsize.height))));
  const int quick_iterations = options.grabcut.rect_iterations;
  // The working-size picture of step 3, made now: the final pass may start before the choice
  // is complete (below).
  const double ws = std::min(1.0, static_cast<double>(options.working_size) / long_side);
  const cv::Mat working = resized(image.bgr, ws);
  const cv::Size wsize = working.size();
  const int pad = std::max(
      2, static_cast<int>(std::lround(options.box_padding * std::max(wsize.width, wsize.height))));
  CharacterRegions regions;
  // The candidate boxes, in the order that breaks ties of box_score.
  enum : std::size_t {
    kCentred,        // 3 % in from the frame
    kInner,          // 15 % in from the frame
    kStrictRegions,  // the stricter regions' box
    kOpenBottom,     // 3 % in from the frame, its bottom side the frame's
    kFirstProposal   // the edge-box proposals, best first
  };
  const std::size_t n_proposals = static_cast<std::size_t>(options.proposals.count);
  std::vector<Candidate> candidates(choosing ? kFirstProposal + n_proposals : std::size_t{0});
  // GrabCut from the regions' box and seeds, first pass included: with no box choice, or when
  // no box gave a matte worth scoring.
  auto regions_input = [&] {
    GrabCutInput in;
    in.bgr = working;
    in.box = padded(scale_rect(regions.box, ws / rs, wsize), pad, wsize);
    in.sure_fg = nearest(regions.character, wsize);
    if (options.grabcut.background_regions) in.sure_bg = nearest(regions.background, wsize);
    in.likely_fg = nearest(regions.character, wsize);  // with init_with_regions only
    return in;
  };
  // Which kind of box candidate `best` of the box choice is, as the report names it.
  auto kind_of = [&](std::size_t i) -> std::string {
    if (i >= kFirstProposal) return "edge-box";
    return i == kStrictRegions ? "strict-regions" : i == kOpenBottom ? "open-bottom" : "centred";
  };
  auto box_from = [&](std::size_t best) -> std::string {
    return std::isfinite(candidates[best].score) ? kind_of(best) : "regions";
  };
  // The constrained pass's input when candidate `best` has won the box choice (3 below).
  auto chosen_input = [&](std::size_t best) {
    const Candidate& chosen = candidates[best];
    if (!std::isfinite(chosen.score)) return regions_input();
    GrabCutInput in;
    in.bgr = working;
    // The quick GrabCut's character starts the constrained pass (coarse_first_pass) or seeds
    // the first; the regions chosen as the character are definite only inside it, and background
    // regions are definite background only away from it.
    if (options.coarse_first_pass) in.coarse_fg = chosen.fg;
    in.box = padded(scale_rect(chosen.box, ws / cs, wsize), pad, wsize);
    // The stricter regions' box may leave out a part of the character that the looser one
    // holds; GrabCut may take it back inside the looser box.
    if (best == kStrictRegions)
      in.box |= padded(scale_rect(regions.box, ws / rs, wsize), pad, wsize);
    in.likely_fg = nearest(chosen.fg, wsize);
    in.sure_fg = in.likely_fg & nearest(regions.character, wsize);
    cv::Mat near_fg;
    cv::dilate(in.likely_fg, near_fg, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
    if (options.grabcut.background_regions)
      in.sure_bg = nearest(regions.background, wsize) & ~near_fg;
    return in;
  };
  // The best box among `candidates` by box_score, a proposal's less proposals.margin, the
  // earlier one on ties, over those marked in `among`.
  auto rank = [&](std::size_t i) {
    return candidates[i].score - (i >= kFirstProposal ? options.proposals.margin : 0.0);
  };
  auto best_of = [&](const std::vector<bool>& among) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < candidates.size(); ++i)
      if (among[i] && (!among[best] || rank(i) > rank(best))) best = i;
    return best;
  };
  // The candidate boxes as jobs for both threads: the centred ones at once, the stricter
  // regions' box when the regions are found; whichever thread is free takes the next one. A thread
  // waits only while the regions are being found on the other; cv::parallel_for_ hands out its
  // stripes in order, so a single thread (nested or serial run) finds the regions first and
  // never waits.
  std::mutex jobs_mutex;
  std::condition_variable jobs_ready;
  std::vector<std::pair<std::size_t, cv::Rect>> jobs;  // candidate index, box at choice_size
  if (choosing) {
    jobs.emplace_back(kCentred, centred_box(qsize, 0.03));
    jobs.emplace_back(kOpenBottom, centred_box(qsize, 0.03, true));
    jobs.emplace_back(kInner, centred_box(qsize, 0.15));
  }
  bool regions_known = false;
  std::vector<bool> done(candidates.size(), true);  // false while a queued candidate is unscored
  for (const auto& job : jobs) done[job.first] = false;
  int running = 0;  // candidates being scored now
  // The final pass run ahead. A thread with no box left to try while the other still scores
  // one runs the constrained pass (3 below) for the best box so far; when the last box is
  // scored and has beaten that one, the thread that scored it runs the pass for it at once,
  // beside the first. The pass whose box won is used (its result depends only on its input and
  // the seed), so the matte is the one the pass after the choice would give.
  struct Ahead {
    std::size_t best = 0;
    cv::Rect box;  // its box at working_size
    cv::Mat hard;
    std::exception_ptr failure;
    double ms = 0;
  };
  std::array<Ahead, 2> ahead;
  int n_ahead = 0;  // passes started ahead
  auto run_ahead = [&](Ahead& a) {
    const auto t = Clock::now();
    try {
      SeededRng ahead_rng(options.seed);  // as the pass on the calling thread below
      const GrabCutInput in = chosen_input(a.best);
      a.box = in.box;
      a.hard = grabcut_refine(in, options.grabcut);
    } catch (...) {
      a.failure = std::current_exception();
    }
    a.ms = ms_since(t);
  };
  auto work = [&] {
    for (;;) {
      std::pair<std::size_t, cv::Rect> job;
      {
        std::unique_lock<std::mutex> lock(jobs_mutex);
        jobs_ready.wait(lock, [&] { return !jobs.empty() || regions_known; });
        if (jobs.empty()) {
          if (n_ahead > 0 || running == 0 || regions.box.area() == 0) return;
          Ahead& a = ahead[static_cast<std::size_t>(n_ahead++)];
          a.best = best_of(done);
          lock.unlock();
          run_ahead(a);
          return;
        }
        job = jobs.front();  // in the order given: the 3 % centred box first, from the start
        jobs.erase(jobs.begin());
        ++running;
      }
      Candidate c = try_box(quick, *quick_pairs, job.second, quick_iterations,
                            options.choice_start_step, options.seed);
      std::unique_lock<std::mutex> lock(jobs_mutex);
      candidates[job.first] = std::move(c);
      done[job.first] = true;
      --running;
      if (n_ahead == 1 && running == 0 && jobs.empty() && regions_known) {
        const std::size_t best = best_of(done);  // every box is scored: the winner
        if (best != ahead[0].best) {
          Ahead& a = ahead[static_cast<std::size_t>(n_ahead++)];
          a.best = best;
          lock.unlock();
          run_ahead(a);
        }
      }
    }
  };
  auto regions_known_now = [&] {
    {
      std::lock_guard<std::mutex> lock(jobs_mutex);
      regions_known = true;
    }
    jobs_ready.notify_all();
  };
  side_by_side(
      [&] {
        std::vector<cv::Rect> proposals;
        try {
          SeededRng task_rng(options.seed);  // this task's thread: k-means of the region choice
          const cv::Mat phases =
              chan_vese_phases(chan_vese_data(small), options.chan_vese, options.split_depth);
          regions = find_character_regions(small, phases, options.regions);
          if (choosing && regions.box.area() > 0)
            proposals = edge_box_proposals(quick, options.proposals);
        } catch (...) {
          regions_known_now();  // the other thread must not wait for boxes that never come
          throw;
        }
        if (choosing && regions.box.area() > 0) {
          const int ppad = static_cast<int>(
              std::lround(options.proposals.padding * std::max(qsize.width, qsize.height)));
          std::lock_guard<std::mutex> lock(jobs_mutex);
          if (regions.strict_box.area() > 0) {
            jobs.emplace_back(kStrictRegions,
                              padded(scale_rect(regions.strict_box, cs / rs, qsize), qpad, qsize));
            done[kStrictRegions] = false;
          }
          for (std::size_t i = 0; i < proposals.size(); ++i) {
            jobs.emplace_back(kFirstProposal + i, padded(proposals[i], ppad, qsize));
            done[kFirstProposal + i] = false;
          }
        }
        regions_known_now();
        work();
      },
      work);
  summary.phases = 1 << options.split_depth;
  summary.regions = static_cast<int>(regions.info.size());
  for (const RegionInfo& r : regions.info) summary.character_regions += r.character ? 1 : 0;
  summary.regions_ms = ms_since(t0);

  // 3. GrabCut from the box, then with the region constraints, at working_size.
  const auto t1 = Clock::now();
  GrabCutInput gc;
  gc.bgr = working;
  std::optional<std::size_t> won;  // the box choice's winner
  if (options.hint_rect) {
    gc.box = scale_rect(*options.hint_rect & frame, ws, wsize);
    if (options.grabcut.background_regions) gc.sure_bg = nearest(regions.background, wsize);
    cv::Mat inside(wsize, CV_8U, cv::Scalar(0));
    inside(gc.box).setTo(255);
    gc.sure_fg = nearest(regions.character, wsize) & inside;
    matte.source = "user-rect";
  } else if (!options.hint_mask.empty()) {
    const cv::Mat user = nearest(options.hint_mask >= 128, wsize);
    gc.box = padded(bounding_box(user), pad, wsize);
    gc.sure_fg = user;
    gc.sure_bg = ~user;
    matte.source = "user-mask";
  } else {
    if (regions.box.area() == 0) {
      throw Error(ErrorCode::nothing_to_animate,
                  "no character found: nothing in the picture stands out from its border");
    }
    if (choosing) {
      won = best_of(std::vector<bool>(candidates.size(), true));
      summary.box_from = box_from(*won);
      for (std::size_t i = 0; i < candidates.size(); ++i)
        if (candidates[i].box.area() > 0)
          summary.candidates.push_back(
              {kind_of(i), scale_rect(candidates[i].box, 1.0 / cs, full), candidates[i].score});
      summary.box_candidates = static_cast<int>(summary.candidates.size());
    } else {
      gc = regions_input();
    }
    matte.source = "level-set-grabcut";
  }
  // The pass run ahead for the winning box, if one was.
  const Ahead* ran_ahead = nullptr;
  for (int i = 0; won && i < n_ahead; ++i)
    if (ahead[static_cast<std::size_t>(i)].best == *won)
      ran_ahead = &ahead[static_cast<std::size_t>(i)];
  if (won && !ran_ahead) gc = chosen_input(*won);
  if (options.coarse_first_pass && !choosing && options.hint_mask.empty()) {
    // No box choice ran: the first pass runs on its own at choice_size.
    gc.coarse_fg = quick_grabcut(quick, scale_rect(gc.box, cs / ws, qsize), quick_iterations,
                                 options.choice_start_step, options.seed);
  }
  summary.working_box = scale_rect(ran_ahead ? ran_ahead->box : gc.box, 1.0 / ws, full);
  cv::Mat hard_small;
  if (ran_ahead) {
    if (ran_ahead->failure) std::rethrow_exception(ran_ahead->failure);
    hard_small = ran_ahead->hard;
    summary.final_pass_ahead = true;
    summary.grabcut_ms = ran_ahead->ms;
  } else {
    SeededRng pass_rng(
        options.seed);  // the side-by-side tasks may have used this thread's generator
    hard_small = grabcut_refine(gc, options.grabcut);
    summary.grabcut_ms = ms_since(t1);
  }

  // 4. Full size: upsample, solve the band around the boundary again (band_refine), snap to the
  // picture's edges and soften the boundary.
  const auto t2 = Clock::now();
  const cv::Mat hard = wsize == full
                           ? hard_small
                           : band_refine(image.bgr, resize_mask(hard_small, full), options.grabcut);
  matte.alpha = soft_alpha(hard, image.bgr, 1.0 / ws, options.soft);
  matte.box = bounding_box(matte.alpha);
  if (matte.box.area() == 0) throw Error(ErrorCode::nothing_to_animate, "no character found");
  matte.regions = nearest(regions.components, full);
  matte.regions.setTo(0, matte.alpha < 128);
  summary.refine_ms = ms_since(t2);
  summary.total_ms = ms_since(t0);
  return matte;
}

}  // namespace charanim
