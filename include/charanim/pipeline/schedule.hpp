#pragma once
// The animation schedule: which pose time t each output frame shows.

#include <optional>
#include <string>
#include <vector>

namespace charanim {

struct Schedule {
  int frames = 24;    // frames in the output file, the whole loop included
  double fps = 12.0;  // frames per second
  std::optional<std::string> validate() const;
};

// Ping-pong A → B → A: frame i of n shows t = 1 − |1 − 2i/n|, so frame 0 is A, frame n/2 is B
// and the frame after the last would be A again (a seamless loop).
std::vector<double> pingpong_times(int frames);

}  // namespace charanim
