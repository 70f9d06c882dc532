#pragma once
// Progress reporting for long work. The library reports stages and steps; the CLI renders a bar
// on a terminal. Implementations must be cheap: step() is called once per frame.

#include <string_view>

namespace charanim {

class Progress {
 public:
  virtual ~Progress() = default;
  // A new stage starts; `total` steps are expected (0 = unknown).
  virtual void begin_stage(std::string_view name, int total) = 0;
  // `done` of the stage's steps are finished.
  virtual void step(int done) = 0;
  virtual void end_stage() = 0;
};

// Says nothing. Use it where no one is watching.
class NullProgress final : public Progress {
 public:
  void begin_stage(std::string_view, int) override {}
  void step(int) override {}
  void end_stage() override {}
};

// A stage for the length of a scope.
class ProgressStage {
 public:
  ProgressStage(Progress& progress, std::string_view name, int total) : progress_(progress) {
    progress_.begin_stage(name, total);
  }
  ~ProgressStage() { progress_.end_stage(); }
  void step(int done) { progress_.step(done); }
  ProgressStage(const ProgressStage&) = delete;
  ProgressStage& operator=(const ProgressStage&) = delete;

 private:
  Progress& progress_;
};

}  // namespace charanim
