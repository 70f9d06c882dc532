// One 1920×1080 frame rendered by FrameRenderer beside the render floor of METRICS.md (two
// cv::remap with fixed-point maps + cv::addWeighted over the whole frame), in the same run.
// The picture is a real one: a composite of ../shared/data/composites with its true mask,
// scaled to cover 1920×1080; key pose B is its mirror; the fields are smooth (a bend that moves
// the character's box by up to 24 px), as the fit would give. Report: render ÷ floor, printed
// as the counter `ratio_to_floor` of BM_RenderFrame (the two timed alternately, frame by frame).

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/render/frame_renderer.hpp"

namespace {

namespace fs = std::filesystem;

const char* const kPicture = "composites/composite_openclipart_a_happy_boy_01";

struct Scene {
  charanim::KeyPoses poses;
  cv::Mat d_ab, d_ba, plate;
  bool real = false;
};

// Scales to cover `size` and crops the middle.
cv::Mat cover(const cv::Mat& m, cv::Size size, int interpolation) {
  const double s = std::max(size.width / double(m.cols), size.height / double(m.rows));
  cv::Mat r;
  cv::resize(m, r, cv::Size(), s, s, interpolation);
  return r(cv::Rect((r.cols - size.width) / 2, (r.rows - size.height) / 2, size.width, size.height)).clone();
}

const Scene& scene() {
  static const Scene s = [] {
    Scene s;
    const cv::Size size(1920, 1080);
    const fs::path base = fs::path(CHARANIM_SHARED_DATA) / kPicture;
    cv::Mat bgr = cv::imread(base.string() + ".jpg", cv::IMREAD_COLOR);
    cv::Mat mask = cv::imread(base.string() + ".mask.png", cv::IMREAD_GRAYSCALE);
    if (!bgr.empty() && !mask.empty()) {
      s.real = true;
      bgr = cover(bgr, size, cv::INTER_AREA);
      mask = cover(mask, size, cv::INTER_LINEAR);
    } else {
      std::fprintf(stderr, "render_benchmark: %s not found; using a generated picture\n", base.c_str());
      bgr.create(size, CV_8UC3);
      cv::randu(bgr, 0, 255);
      mask = cv::Mat::zeros(size, CV_8UC1);
      cv::ellipse(mask, {960, 540}, {300, 420}, 0, 0, 360, 255, cv::FILLED);
    }
    const cv::Rect box = cv::boundingRect(mask >= 128);
    s.poses.a = {bgr, mask};
    cv::Mat bgr_b = bgr.clone(), mask_b = mask.clone();
    cv::flip(bgr(box), bgr_b(box), 1);
    cv::flip(mask(box), mask_b(box), 1);
    s.poses.b = {bgr_b, mask_b};
    s.poses.part.box = box;
    s.poses.part.mask = mask.clone();
    s.poses.part.kind = "whole";
    s.d_ab.create(size, CV_32FC2);
    const cv::Point2f c(box.x + box.width / 2.f, box.y + box.height / 2.f);
    const float r = 0.6f * std::max(box.width, box.height);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        const float g = std::exp(-((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (2 * r * r));
        s.d_ab.at<cv::Vec2f>(y, x) = cv::Vec2f(24 * g * std::sin((y - c.y) / r), 8 * g * std::cos((x - c.x) / r));
      }
    s.d_ba = -s.d_ab;
    s.plate = bgr.clone();
    return s;
  }();
  return s;
}

// The render floor of METRICS.md for one frame at time t: two cv::remap with fixed-point maps
// over the whole frame and cv::addWeighted.
struct Floor {
  cv::Mat m1, m2, a, b, out;
  explicit Floor(const Scene& s) {
    cv::Mat map(s.d_ab.size(), CV_32FC2);
    for (int y = 0; y < map.rows; ++y)
      for (int x = 0; x < map.cols; ++x)
        map.at<cv::Vec2f>(y, x) = cv::Vec2f(x, y) + s.d_ab.at<cv::Vec2f>(y, x) * 0.5f;
    cv::convertMaps(map, cv::noArray(), m1, m2, CV_16SC2);
  }
  void run(const Scene& s) {
    cv::remap(s.poses.a.bgr, a, m1, m2, cv::INTER_LINEAR);
    cv::remap(s.poses.b.bgr, b, m1, m2, cv::INTER_LINEAR);
    cv::addWeighted(a, 0.5, b, 0.5, 0, out);
    benchmark::DoNotOptimize(out.data);
  }
};

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void BM_RenderFloor(benchmark::State& state) {
  const Scene& s = scene();
  Floor floor(s);
  for (auto _ : state) floor.run(s);
  state.counters["real_picture"] = s.real;
}
BENCHMARK(BM_RenderFloor)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

// Each iteration times one floor frame and then one rendered frame, back to back, so that the
// ratio compares the two under the same machine load (a floor measured seconds earlier on a
// shared 2-core machine drifts by ±15 %). The benchmark's own time is the rendered frame's.
void BM_RenderFrame(benchmark::State& state) {
  const Scene& s = scene();
  Floor floor(s);
  const charanim::FrameRenderer renderer(s.poses, s.d_ab, s.d_ba, s.plate);
  double t = 0.05, floor_ms = 0, frame_ms = 0;
  cv::Mat frame, previous;  // as the animate loop does: two frame buffers, swapped
  for (auto _ : state) {
    Clock::time_point start = Clock::now();
    floor.run(s);
    floor_ms += ms_since(start);
    start = Clock::now();
    renderer.render_into(t, t, frame);
    benchmark::DoNotOptimize(frame.data);
    std::swap(frame, previous);
    const double ms = ms_since(start);
    frame_ms += ms;
    state.SetIterationTime(ms / 1000);
    t = t > 0.9 ? 0.05 : t + 0.1;  // a different in-between frame each time
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["floor_ms"] = floor_ms / n;
  state.counters["ratio_to_floor"] = frame_ms / floor_ms;
}
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond)->UseManualTime()->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
