#include "charanim/pipeline/schedule.hpp"

#include <cmath>

#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> Schedule::validate() const {
  return first_problem({check_range("frames", frames, 2, 100000), check_range("fps", fps, 0.1, 120.0)});
}

std::vector<double> pingpong_times(int frames) {
  std::vector<double> t(static_cast<std::size_t>(frames));
  for (int i = 0; i < frames; ++i) t[static_cast<std::size_t>(i)] = 1.0 - std::abs(1.0 - 2.0 * i / frames);
  return t;
}

}  // namespace charanim
