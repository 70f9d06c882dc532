#include "charanim/pipeline/schedule.hpp"

#include <algorithm>
#include <cmath>

#include "charanim/core/options.hpp"

namespace charanim {

std::string to_string(LoopMode mode) { return enum_name(mode); }

std::string to_string(Easing easing) { return enum_name(easing); }

std::optional<LoopMode> parse_loop_mode(const std::string& name) {
  return enum_from_name<LoopMode>(name);
}

std::optional<Easing> parse_easing(const std::string& name) { return enum_from_name<Easing>(name); }

double Schedule::effective_fps() const { return duration > 0 ? frames / duration : fps; }

int Schedule::loop_count() const { return loop == LoopMode::once ? 1 : 0; }

int Schedule::moving_frames() const { return frames - 2 * hold; }

std::optional<std::string> Schedule::validate() const {
  if (auto p = first_problem({check_range("frames", frames, 2, 100000),
                              check_range("fps", fps, 0.1, 120.0),
                              check_range("duration", duration, 0.0, 86400.0),
                              check_range("hold", hold, 0, 100000)})) {
    return p;
  }
  if (duration > 0) {
    if (auto p = check_range("frames / duration (the frame rate)", effective_fps(), 0.1, 120.0)) return p;
  }
  if (moving_frames() < 2) {
    return "hold " + std::to_string(hold) + " leaves fewer than 2 moving frames of " +
           std::to_string(frames) + ": use more frames or a shorter hold";
  }
  return std::nullopt;
}

std::vector<double> pingpong_times(int frames) {
  std::vector<double> t(static_cast<std::size_t>(frames));
  for (int i = 0; i < frames; ++i) t[static_cast<std::size_t>(i)] = 1.0 - std::abs(1.0 - 2.0 * i / frames);
  return t;
}

std::vector<double> schedule_times(const Schedule& s) {
  const int n = s.moving_frames();
  std::vector<double> moving;
  std::size_t hold_a = 0, hold_b = 0;  // indices after which the holds go
  if (s.loop == LoopMode::pingpong) {
    moving = pingpong_times(n);
    hold_b = static_cast<std::size_t>(std::max_element(moving.begin(), moving.end()) - moving.begin());
  } else {
    moving.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) moving[static_cast<std::size_t>(i)] = static_cast<double>(i) / (n - 1);
    hold_b = moving.size() - 1;
  }
  if (s.easing == Easing::smooth) {
    for (double& t : moving) t = t * t * (3 - 2 * t);
  }
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(s.frames));
  for (std::size_t i = 0; i < moving.size(); ++i) {
    out.push_back(moving[i]);
    if (i == hold_a || i == hold_b) out.insert(out.end(), static_cast<std::size_t>(s.hold), moving[i]);
  }
  return out;
}

}  // namespace charanim
