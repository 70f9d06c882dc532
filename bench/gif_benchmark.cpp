// GIF encoding per frame of a 1-megapixel animation: GifWriter (one global palette from three
// samples, frames remapped in parallel and written in order) beside its baseline in the same
// binary, libimagequant's own serial remap of every whole frame to that palette (what each
// frame cost when frames were remapped one after another). The frames are a real portrait,
// slid and turned a little more each frame, so every frame changes almost everywhere.
// Report: BM_GifWriterFrame's counters ms_per_frame (the writer, whole file ÷ frames),
// serial_remap_ms_per_frame and ratio_to_serial_remap (the two timed alternately).

#include <benchmark/benchmark.h>

#include <libimagequant.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/io/animation_writer.hpp"

namespace {

namespace fs = std::filesystem;

const char* const kPicture = "portraits/painting_mona-lisa.jpg";
constexpr int kFrames = 24;

// BGRA frames of the picture (or of noise when it is missing), each turned and slid further.
const std::vector<cv::Mat>& frames() {
  static const std::vector<cv::Mat> f = [] {
    cv::Mat bgr =
        cv::imread((fs::path(CHARANIM_SHARED_DATA) / kPicture).string(), cv::IMREAD_COLOR);
    if (bgr.empty()) {
      std::fprintf(stderr, "gif_benchmark: %s not found; using noise\n", kPicture);
      bgr.create(1120, 950, CV_8UC3);
      cv::randu(bgr, 0, 255);
    }
    std::vector<cv::Mat> out;
    for (int i = 0; i < kFrames; ++i) {
      const cv::Mat m = cv::getRotationMatrix2D({bgr.cols / 2.f, bgr.rows / 2.f}, 0.25 * i, 1.0);
      cv::Mat moved, bgra;
      cv::warpAffine(bgr, moved, m, bgr.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
      cv::cvtColor(moved, bgra, cv::COLOR_BGR2BGRA);
      out.push_back(bgra);
    }
    return out;
  }();
  return f;
}

// The baseline: one palette from the same three samples, every whole frame remapped to it in
// turn. Returns ms for all frames.
double serial_remap_ms(const std::vector<cv::Mat>& rgba) {
  liq_attr* attr = liq_attr_create();
  liq_set_speed(attr, 4);
  liq_set_max_colors(attr, 255);
  liq_histogram* hist = liq_histogram_create(attr);
  for (std::size_t i : {std::size_t{0}, rgba.size() / 2, rgba.size() - 1}) {
    liq_image* image = liq_image_create_rgba(attr, rgba[i].data, rgba[i].cols, rgba[i].rows, 0);
    liq_histogram_add_image(hist, attr, image);
    liq_image_destroy(image);
  }
  liq_result* result = nullptr;
  if (liq_histogram_quantize(hist, attr, &result) != LIQ_OK) std::abort();
  liq_set_dithering_level(result, 1.0f);
  std::vector<std::uint8_t> indices(rgba[0].total());
  const auto start = std::chrono::steady_clock::now();
  for (const cv::Mat& m : rgba) {
    liq_image* image = liq_image_create_rgba(attr, m.data, m.cols, m.rows, 0);
    liq_write_remapped_image(result, image, indices.data(), indices.size());
    liq_image_destroy(image);
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  liq_result_destroy(result);
  liq_histogram_destroy(hist);
  liq_attr_destroy(attr);
  return ms;
}

// The writer's ms for the whole file: samples, palette, every frame, finish.
double writer_ms(const std::vector<cv::Mat>& bgra, const fs::path& out) {
  charanim::AnimationSpec spec;
  spec.size = bgra[0].size();
  spec.frames = static_cast<int>(bgra.size());
  const auto start = std::chrono::steady_clock::now();
  const auto writer = charanim::open_animation_writer(out, charanim::OutputFormat::gif, spec);
  for (std::size_t i : {std::size_t{0}, bgra.size() / 2, bgra.size() - 1})
    writer->add_palette_sample(bgra[i]);
  for (const cv::Mat& m : bgra) writer->push(m);
  writer->finish();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

// The two alternately, file by file; the manual time is the writer's.
void BM_GifWriterFrame(benchmark::State& state) {
  const std::vector<cv::Mat>& f = frames();
  std::vector<cv::Mat> rgba(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) cv::cvtColor(f[i], rgba[i], cv::COLOR_BGRA2RGBA);
  const fs::path out = fs::temp_directory_path() / "charanim_gif_benchmark.gif";
  double writer_total = 0, serial_total = 0;
  for (auto _ : state) {
    serial_total += serial_remap_ms(rgba);
    const double ms = writer_ms(f, out);
    writer_total += ms;
    state.SetIterationTime(ms / 1000);
  }
  fs::remove(out);
  const double n = static_cast<double>(state.iterations()) * kFrames;
  state.counters["ms_per_frame"] = writer_total / n;
  state.counters["serial_remap_ms_per_frame"] = serial_total / n;
  state.counters["ratio_to_serial_remap"] = writer_total / serial_total;
}

}  // namespace

BENCHMARK(BM_GifWriterFrame)->Unit(benchmark::kMillisecond)->UseManualTime()->MinTime(2.0);

BENCHMARK_MAIN();
