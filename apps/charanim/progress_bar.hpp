#pragma once
// The CLI's rendering of charanim::Progress: a one-line bar on stderr, redrawn in place.

#include <chrono>
#include <string>
#include <string>

#include "charanim/core/progress.hpp"

namespace charanim::cli {

class ProgressBar final : public Progress {
 public:
  // Silent unless `enabled` (stderr is a terminal and -q was not given).
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  void begin_stage(std::string_view name, int total) override;
  void step(int done) override;
  void end_stage() override;
  // Prints one line on stderr (always, even when the bar is silent), keeping the bar intact.
  void message(const std::string& line);

  // True when stderr is a terminal.
  static bool stderr_is_terminal();

 private:
  void draw(int done);
  int done_ = 0;
  bool enabled_;
  std::string stage_;
  int total_ = 0;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace charanim::cli
