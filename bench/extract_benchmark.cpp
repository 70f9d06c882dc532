// Extraction speed (METRICS.md "Extraction", "extract ms"): the whole automatic extraction stage
// beside its peer, cv::grabCut given a box (5 iterations, GC_INIT_WITH_RECT), on the same real
// pictures from ../shared/data/masks in the same run. Report the ratio of medians.
//
//   bench/extract_benchmark --benchmark_repetitions=3 --benchmark_report_aggregates_only=true

#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/random.hpp"
#include "charanim/extract/extract.hpp"
#include "charanim/io/image_io.hpp"

namespace {

namespace fs = std::filesystem;

struct Picture {
  std::string name;
  charanim::Image image;
  cv::Rect box;  // ground-truth box for the peer
};

// A fixed spread of sizes and contents (photos, dolls) from ../shared/data/masks.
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
BENCHMARK(BM_ExtractOneMegapixel)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
