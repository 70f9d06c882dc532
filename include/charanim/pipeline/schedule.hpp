#pragma once
// The animation schedule: how many frames, at what rate, and which pose time t each frame shows
// (the schedule belongs to the animation options, not to the writers).
//
// Pose time t runs from 0 (key pose A) to 1 (key pose B). The loop mode says how the frames walk
// through t, the easing reshapes t inside each move, and the hold repeats each key pose.

#include <optional>
#include <string>
#include <vector>

#include "charanim/core/enum_names.hpp"

namespace charanim {

enum class LoopMode {
  pingpong,  // A → B → A, looping seamlessly (the frame after the last would be A again)
  forward,   // A → B, looping (jumps from B back to A)
  once,      // A → B, played once, ending on B
};

enum class Easing {
  linear,  // constant speed
  smooth,  // smoothstep 3u² − 2u³: starts and stops gently at each key pose
};

CHARANIM_ENUM_NAMES(LoopMode, {LoopMode::pingpong, "pingpong"}, {LoopMode::forward, "forward"},
                    {LoopMode::once, "once"});
CHARANIM_ENUM_NAMES(Easing, {Easing::linear, "linear"}, {Easing::smooth, "smooth"});

std::string to_string(LoopMode mode);
std::string to_string(Easing easing);
std::optional<LoopMode> parse_loop_mode(const std::string& name);
std::optional<Easing> parse_easing(const std::string& name);

struct Schedule {
  int frames = 24;                      // frames in the output file, the whole loop and holds included
  double fps = 12.0;                    // frames per second (ignored when duration > 0)
  double duration = 0;                  // seconds for the whole file; > 0 sets fps = frames / duration
  LoopMode loop = LoopMode::pingpong;   // how the frames walk from A to B
  Easing easing = Easing::linear;       // speed profile of each move
  int hold = 0;                         // extra frames showing each key pose (A and B) unchanged
  std::optional<std::string> validate() const;

  // The frame rate actually used: frames / duration when a duration is given, else fps.
  double effective_fps() const;
  // Times the file plays: 0 = forever (pingpong, forward), 1 = once.
  int loop_count() const;
  // Frames that move (frames minus the held copies).
  int moving_frames() const;
};

// The pose time of every output frame, frames() of them, in order. Blend weights equal times.
// pingpong with n moving frames: t_i = 1 − |1 − 2i/n| (frame 0 is A, frame n/2 is B), then
//   `hold` copies are inserted after A and after the frame nearest B;
// forward and once: t_i = i/(n − 1) (A … B), `hold` copies after A and after B.
// Easing maps each t through e(t) (smooth: 3t² − 2t³).
std::vector<double> schedule_times(const Schedule& schedule);

// Ping-pong A → B → A with linear easing and no hold: t_i = 1 − |1 − 2i/n|.
std::vector<double> pingpong_times(int frames);

}  // namespace charanim
