#pragma once
// `charanim animate`: options and the call into the pipeline. One input → one output; several
// inputs (or -o ending in '/') → batch mode, one output per input in the folder.

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "charanim/pipeline/animate.hpp"

namespace charanim::cli {

struct AnimateCli {
  std::vector<std::string> inputs;
  std::string output;
  std::string report;
  std::string format;
  std::string part = "auto";
  std::string rect;  // --rect x,y,w,h: seeds extraction
  std::string mask;  // --mask MASK.png: seeds extraction
  std::string config;       // --config: loaded before the other flags are applied
  std::string save_config;  // --save-config
  int jobs = 1;             // -j: inputs animated at once in batch mode
  bool quiet = false;
  AnimateOptions options;
  // Set by setup_animate; run_animate asks them whether a flag was given.
  CLI::Option* fps_option = nullptr;
  CLI::Option* part_option = nullptr;
};

// Registers the subcommand and its flags on `app`; values land in `cli`.
CLI::App* setup_animate(CLI::App& app, AnimateCli& cli);
// Runs it; throws charanim::Error (single input) or reports each failed input on stderr and
// returns the first failure's exit code (batch).
int run_animate(AnimateCli& cli);

}  // namespace charanim::cli
