#include "progress_bar.hpp"

#include <unistd.h>

#include <cstdio>

namespace charanim::cli {

bool ProgressBar::stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

void ProgressBar::begin_stage(std::string_view name, int total) {
  stage_ = name;
  total_ = total;
  started_ = std::chrono::steady_clock::now();
  draw(0);
}

void ProgressBar::step(int done) { draw(done); }

void ProgressBar::message(const std::string& line) {
  if (enabled_) std::fputs("\r\033[K", stderr);  // clear the bar's line
  std::fprintf(stderr, "%s\n", line.c_str());
  if (enabled_ && !stage_.empty()) draw(done_);
  std::fflush(stderr);
}

void ProgressBar::end_stage() {
  if (!enabled_) return;
  draw(total_);
  std::fputc('\n', stderr);
  std::fflush(stderr);
  stage_.clear();
}

void ProgressBar::draw(int done) {
  done_ = done;
  if (!enabled_) return;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  if (total_ <= 0) {
    std::fprintf(stderr, "\r%-10s %6.1fs", stage_.c_str(), seconds);
  } else {
    constexpr int kWidth = 30;
    const int filled = done * kWidth / total_;
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
    bar[kWidth] = '\0';
    std::fprintf(stderr, "\r%-10s [%s] %d/%d %6.1fs", stage_.c_str(), bar, done, total_, seconds);
  }
  std::fflush(stderr);
}

}  // namespace charanim::cli
