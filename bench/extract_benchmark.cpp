// Extraction speed (METRICS.md "Extraction", "extract ms"): the whole automatic extraction stage
// beside its peer, cv::grabCut given a box (5 iterations, GC_INIT_WITH_RECT), on the same real
// test pictures with true masks in the same run. Report the ratio of medians. BM_BandRefine
// and BM_GrabCutOnBandBox time step 4's full-size band against cv::grabCut on the band's box;
// BM_GrabCutSolve and BM_CvGrabCut time grabcut_solve against cv::grabCut on the same box
// (3 iterations from the 3 % box at the box choice's 200 px, and at working_size's 320 px);
// BM_WithinDistance and BM_DiscDilation the "near the kept pieces" test of character_pieces at
// 12 megapixels (piece_gap 0.04: 160 px) by the distance transform and by cv::dilate with a disc;
// BM_NearBothLabels and BM_DilateErode soft_alpha's edge band there (38 px: 2 × 1.5 × 12.5).
//
//   bench/extract_benchmark --benchmark_repetitions=3 --benchmark_report_aggregates_only=true

#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/image.hpp"
#include "charanim/core/random.hpp"
#include "charanim/extract/extract.hpp"
#include "charanim/extract/grabcut_refine.hpp"
#include "charanim/extract/grabcut_solve.hpp"
#include "charanim/io/image_io.hpp"

namespace {

namespace fs = std::filesystem;

struct Picture {
  std::string name;
  charanim::Image image;
  cv::Rect box;  // ground-truth box for the peer
};

// A fixed spread of sizes and contents (photos, dolls) among the test pictures with masks.
const std::vector<Picture>& pictures() {
  static const std::vector<Picture> all = [] {
    std::vector<Picture> out;
    const fs::path folder = fs::path(CHARANIM_SHARED_DATA) / "masks";
    for (const char* name : {"grabcut_person7.jpg", "grabcut_llama.png", "grabcut_ceramic.png",
                             "grabcut_106024.jpg", "alphamatting_GT04.jpg", "alphamatting_GT15.jpg"}) {
      const fs::path p = folder / name;
      if (!fs::exists(p)) continue;
      Picture pic;
      pic.name = p.stem().string();
      pic.image = charanim::read_image(p);
      const cv::Mat truth = cv::imread((folder / (pic.name + ".mask.png")).string(), cv::IMREAD_GRAYSCALE);
      std::vector<cv::Point> pts;
      cv::findNonZero(truth >= 128, pts);
      pic.box = cv::boundingRect(pts);
      out.push_back(std::move(pic));
    }
    return out;
  }();
  return all;
}

void BM_Extract(benchmark::State& state) {
  const auto& pics = pictures();
  if (pics.empty()) {
    state.SkipWithError("../shared/data/masks not found");
    return;
  }
  const Picture& pic = pics[static_cast<size_t>(state.range(0)) % pics.size()];
  for (auto _ : state) {
    charanim::Matte m = charanim::extract_character(pic.image);
    benchmark::DoNotOptimize(m.alpha.data);
  }
  state.SetLabel(pic.name + " " + std::to_string(pic.image.width()) + "x" + std::to_string(pic.image.height()));
}

// The peer: what a user gets by drawing the box by hand.
void BM_GrabCutBox5(benchmark::State& state) {
  const auto& pics = pictures();
  if (pics.empty()) {
    state.SkipWithError("../shared/data/masks not found");
    return;
  }
  const Picture& pic = pics[static_cast<size_t>(state.range(0)) % pics.size()];
  for (auto _ : state) {
    charanim::SeededRng rng(1);
    cv::Mat mask(pic.image.size(), CV_8U, cv::Scalar(cv::GC_BGD)), bgd, fgd;
    cv::grabCut(pic.image.bgr, mask, pic.box, bgd, fgd, 5, cv::GC_INIT_WITH_RECT);
    benchmark::DoNotOptimize(mask.data);
  }
  state.SetLabel(pic.name);
}

// The full-size band of step 4 (band_refine) beside its baseline, cv::grabCut run on the band's
// bounding box with definite labels outside the band (the same energy; what band_refine did
// before it made only the band's pixels graph nodes). The matte to refine is the truth solved at
// 320 px and upsampled, so both refine the same boundary.
struct BandCase {
  const Picture* pic = nullptr;
  cv::Mat coarse;
};

BandCase band_case(std::int64_t index) {
  BandCase c;
  const auto& pics = pictures();
  if (pics.empty()) return c;
  c.pic = &pics[static_cast<size_t>(index) % pics.size()];
  const fs::path folder = fs::path(CHARANIM_SHARED_DATA) / "masks";
  const cv::Mat truth =
      cv::imread((folder / (c.pic->name + ".mask.png")).string(), cv::IMREAD_GRAYSCALE) >= 128;
  const double s = 320.0 / std::max(truth.cols, truth.rows);
  cv::Mat small;
  cv::resize(truth, small, cv::Size(), s, s, cv::INTER_AREA);
  cv::resize(small >= 128, c.coarse, truth.size(), 0, 0, cv::INTER_NEAREST);
  return c;
}

void BM_BandRefine(benchmark::State& state) {
  const BandCase c = band_case(state.range(0));
  if (!c.pic) {
    state.SkipWithError("../shared/data/masks not found");
    return;
  }
  const charanim::GrabCutRefineOptions o;
  const int start_step = static_cast<int>(state.range(1));  // 1: cv::grabCut's start, like for like
  for (auto _ : state) {
    charanim::SeededRng rng(1);
    cv::Mat m = charanim::band_refine(c.pic->image.bgr, c.coarse, o, start_step);
    benchmark::DoNotOptimize(m.data);
  }
  state.SetLabel(c.pic->name);
}

void BM_GrabCutOnBandBox(benchmark::State& state) {
  const BandCase c = band_case(state.range(0));
  if (!c.pic) {
    state.SkipWithError("../shared/data/masks not found");
    return;
  }
  const charanim::GrabCutRefineOptions o;
  const cv::Mat& bgr = c.pic->image.bgr;
  const double b = std::lround(o.band * std::max(bgr.cols, bgr.rows));
  for (auto _ : state) {
    charanim::SeededRng rng(1);
    cv::Mat d_in, d_out;
    cv::distanceTransform(c.coarse, d_in, cv::DIST_L2, 3);
    cv::distanceTransform(~c.coarse, d_out, cv::DIST_L2, 3);
    const cv::Mat band = (c.coarse & (d_in <= b)) | (~c.coarse & (d_out <= b));
    const cv::Rect roi = cv::boundingRect(band);
    cv::Mat mask(roi.size(), CV_8U, cv::Scalar(cv::GC_BGD)), bgd, fgd;
    mask.setTo(cv::GC_FGD, c.coarse(roi));
    mask.setTo(cv::GC_PR_BGD, band(roi) & ~c.coarse(roi));
    mask.setTo(cv::GC_PR_FGD, band(roi) & c.coarse(roi));
    cv::grabCut(bgr(roi), mask, cv::Rect(), bgd, fgd, o.band_iterations, cv::GC_INIT_WITH_MASK);
    cv::Mat out(bgr.size(), CV_8U, cv::Scalar(0));  // and the same pieces and holes rules
    out(roi).setTo(255, (mask == cv::GC_FGD) | (mask == cv::GC_PR_FGD));
    out = charanim::without_small_holes(
        charanim::character_pieces(out), o.hole_fraction);
    benchmark::DoNotOptimize(out.data);
  }
  state.SetLabel(c.pic->name);
}

// Picture range(0) at range(1) px long side (INTER_AREA) and the box 3 % in from its frame.
struct BoxCase {
  const Picture* pic = nullptr;
  cv::Mat bgr;
  cv::Rect box;
};

BoxCase box_case(const benchmark::State& state) {
  BoxCase c;
  const auto& pics = pictures();
  if (pics.empty()) return c;
  c.pic = &pics[static_cast<size_t>(state.range(0)) % pics.size()];
  const cv::Mat& full = c.pic->image.bgr;
  const double s = static_cast<double>(state.range(1)) / std::max(full.cols, full.rows);
  cv::resize(full, c.bgr, cv::Size(), s, s, cv::INTER_AREA);
  const int mx = static_cast<int>(std::lround(0.03 * c.bgr.cols));
  const int my = static_cast<int>(std::lround(0.03 * c.bgr.rows));
  c.box = cv::Rect(mx, my, c.bgr.cols - 2 * mx, c.bgr.rows - 2 * my);
  return c;
}

constexpr int kBoxIterations = 3;  // the box choice's (grabcut.rect_iterations)

// Times `solve(bgr, box)` on picture range(0) at range(1) px, k-means from the same seed each time.
template <class Solve>
void time_box_case(benchmark::State& state, Solve solve) {
  const BoxCase c = box_case(state);
  if (!c.pic) {
    state.SkipWithError("../shared/data/masks not found");
    return;
  }
  for (auto _ : state) {
    charanim::SeededRng rng(1);
    benchmark::DoNotOptimize(solve(c.bgr, c.box).data);
  }
  state.SetLabel(c.pic->name);
}

void BM_GrabCutSolve(benchmark::State& state) {
  time_box_case(state, [](const cv::Mat& bgr, const cv::Rect& box) {
    cv::Mat mask(bgr.size(), CV_8U, cv::Scalar(cv::GC_BGD));
    mask(box).setTo(cv::GC_PR_FGD);
    charanim::grabcut_solve(bgr, mask, kBoxIterations);
    return mask;
  });
}

void BM_CvGrabCut(benchmark::State& state) {
  time_box_case(state, [](const cv::Mat& bgr, const cv::Rect& box) {
    cv::Mat mask, bgd, fgd;
    cv::grabCut(bgr, mask, box, bgd, fgd, kBoxIterations, cv::GC_INIT_WITH_RECT);
    return mask;
  });
}

// A 3000 × 4000 mask: the truth of the first bench picture scaled up, and the disc radius of
// character_pieces there.
const cv::Mat& big_mask() {
  static const cv::Mat m = [] {
    const auto& pics = pictures();
    if (pics.empty()) return cv::Mat();
    const fs::path folder = fs::path(CHARANIM_SHARED_DATA) / "masks";
    const cv::Mat truth =
        cv::imread((folder / (pics.front().name + ".mask.png")).string(), cv::IMREAD_GRAYSCALE);
    return charanim::resize_mask(truth >= 128, cv::Size(3000, 4000));
  }();
  return m;
}
constexpr int kBigGap = 160;  // 0.04 × 4000

// Times `f(mask)` on big_mask().
template <class F>
void time_on_big_mask(benchmark::State& state, F f) {
  if (big_mask().empty()) {
    state.SkipWithError("../shared/data/masks not found");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(f(big_mask()).data);
}

void BM_WithinDistance(benchmark::State& state) {
  time_on_big_mask(state, [](const cv::Mat& m) { return charanim::within_distance(m, kBigGap); });
}

void BM_DiscDilation(benchmark::State& state) {
  const cv::Mat disc =
      cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * kBigGap + 1, 2 * kBigGap + 1});
  time_on_big_mask(state, [&](const cv::Mat& m) {
    cv::Mat near;
    cv::dilate(m, near, disc);
    return near;
  });
}

constexpr int kBigSoftBand = 38;

void BM_NearBothLabels(benchmark::State& state) {
  time_on_big_mask(state,
                   [](const cv::Mat& m) { return charanim::near_both_labels(m, kBigSoftBand); });
}

void BM_DilateErode(benchmark::State& state) {
  const cv::Mat se =
      cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * kBigSoftBand + 1, 2 * kBigSoftBand + 1});
  time_on_big_mask(state, [&](const cv::Mat& m) {
    cv::Mat grown, shrunk;
    cv::dilate(m, grown, se);
    cv::erode(m, shrunk, se);
    return cv::Mat(grown != shrunk);
  });
}

// The same extraction on the picture scaled to one megapixel (the ≤ 1.5 s target).
void BM_ExtractOneMegapixel(benchmark::State& state) {
  const auto& pics = pictures();
  if (pics.empty()) {
    state.SkipWithError("../shared/data/masks not found");
    return;
  }
  const Picture& pic = pics.front();
  const double s = std::sqrt(1e6 / pic.image.bgr.total());
  charanim::Image big;
  cv::resize(pic.image.bgr, big.bgr, cv::Size(), s, s, cv::INTER_CUBIC);
  for (auto _ : state) {
    charanim::Matte m = charanim::extract_character(big);
    benchmark::DoNotOptimize(m.alpha.data);
  }
  state.SetLabel(pic.name + " " + std::to_string(big.width()) + "x" + std::to_string(big.height()));
}

BENCHMARK(BM_Extract)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GrabCutBox5)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->UseRealTime();
// Second argument: band_refine's start_step (1, cv::grabCut's start as BM_GrabCutOnBandBox's; 4, the
// default).
BENCHMARK(BM_BandRefine)
    ->ArgsProduct({benchmark::CreateDenseRange(0, 5, 1), {1, 4}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_GrabCutOnBandBox)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GrabCutSolve)
    ->ArgsProduct({benchmark::CreateDenseRange(0, 5, 1), {200, 320}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_CvGrabCut)
    ->ArgsProduct({benchmark::CreateDenseRange(0, 5, 1), {200, 320}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_WithinDistance)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DiscDilation)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_NearBothLabels)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DilateErode)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ExtractOneMegapixel)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
