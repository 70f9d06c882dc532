#pragma once
// `charanim inspect`: pictures of every stage up to the anchors.

#include <string>

#include <CLI/CLI.hpp>

#include "charanim/pipeline/animate.hpp"

namespace charanim::cli {

struct InspectCli {
  std::string input;
  std::string output_dir;
  std::string part = "auto";
  bool quiet = false;
  AnimateOptions options;
};

CLI::App* setup_inspect(CLI::App& app, InspectCli& cli);
int run_inspect(InspectCli& cli);

}  // namespace charanim::cli
