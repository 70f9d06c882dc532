#pragma once
// Seeding. OpenCV's algorithms (k-means inside GrabCut) draw from the thread's cv::theRNG();
// SeededRng sets it for a scope and restores it afterwards, so results depend on the seed only.

#include <cstdint>

#include <opencv2/core.hpp>

namespace charanim {

class SeededRng {
 public:
  explicit SeededRng(std::uint64_t seed) : saved_(cv::theRNG().state) {
    cv::theRNG().state = seed == 0 ? 0x9E3779B97F4A7C15ull : seed;
  }
  ~SeededRng() { cv::theRNG().state = saved_; }
  SeededRng(const SeededRng&) = delete;
  SeededRng& operator=(const SeededRng&) = delete;

 private:
  std::uint64_t saved_;
};

}  // namespace charanim
