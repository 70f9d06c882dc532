// One 1920×1080 frame rendered by FrameRenderer beside the render floor of METRICS.md (two
// cv::remap with fixed-point maps + cv::addWeighted). Report: render time ÷ floor time.

#include <benchmark/benchmark.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "charanim/render/frame_renderer.hpp"

namespace {

struct Scene {
  charanim::KeyPoses poses;
  cv::Mat d_ab, d_ba, plate;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene s;
    const cv::Size size(1920, 1080);
    cv::Mat bgr(size, CV_8UC3);
    cv::randu(bgr, 0, 255);
    cv::Mat alpha = cv::Mat::zeros(size, CV_8UC1);
    cv::ellipse(alpha, {960, 540}, {300, 420}, 0, 0, 360, 255, cv::FILLED);
    s.poses.a = {bgr, alpha};
    s.poses.b = {bgr.clone(), alpha.clone()};
    s.poses.part.box = cv::Rect(660, 120, 600, 840);
    s.poses.part.mask = alpha.clone();
    s.poses.part.kind = "whole";
    s.d_ab.create(size, CV_32FC2);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x)
        s.d_ab.at<cv::Vec2f>(y, x) = cv::Vec2f(20 * std::sin(y / 200.0f), 10 * std::cos(x / 300.0f));
    s.d_ba = -s.d_ab;
    s.plate = cv::Mat(size, CV_8UC3, cv::Scalar(90, 120, 150));
    return s;
  }();
  return s;
}

void BM_RenderFloor(benchmark::State& state) {
  const Scene& s = scene();
  cv::Mat map(s.d_ab.size(), CV_32FC2);
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x) map.at<cv::Vec2f>(y, x) = cv::Vec2f(x, y) + s.d_ab.at<cv::Vec2f>(y, x) * 0.5f;
  cv::Mat m1, m2;
  cv::convertMaps(map, cv::noArray(), m1, m2, CV_16SC2);
  cv::Mat a, b, out;
  for (auto _ : state) {
    cv::remap(s.poses.a.bgr, a, m1, m2, cv::INTER_LINEAR);
    cv::remap(s.poses.b.bgr, b, m1, m2, cv::INTER_LINEAR);
    cv::addWeighted(a, 0.5, b, 0.5, 0, out);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_RenderFloor)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderFrame(benchmark::State& state) {
  const Scene& s = scene();
  const charanim::FrameRenderer renderer(s.poses, s.d_ab, s.d_ba, s.plate);
  for (auto _ : state) {
    cv::Mat frame = renderer.render(0.5, 0.5);
    benchmark::DoNotOptimize(frame.data);
  }
}
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
