#pragma once
// Wall time between laps, for the report's timings (internal to the pipeline).

#include <chrono>

namespace charanim {

class Stopwatch {
 public:
  // Milliseconds since the previous lap (or since construction); starts the next lap.
  double lap_ms() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace charanim
