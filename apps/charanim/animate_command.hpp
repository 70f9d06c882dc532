#pragma once
// `charanim animate`: options and the call into the pipeline.

#include <string>

#include <CLI/CLI.hpp>

#include "charanim/pipeline/animate.hpp"

namespace charanim::cli {

struct AnimateCli {
  std::string input;
  std::string output;
  std::string report;
  std::string format;
  bool quiet = false;
  AnimateOptions options;
};

// Registers the subcommand and its flags on `app`; values land in `cli`.
CLI::App* setup_animate(CLI::App& app, AnimateCli& cli);
// Runs it; throws charanim::Error.
int run_animate(AnimateCli& cli);

}  // namespace charanim::cli
