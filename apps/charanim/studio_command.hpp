#pragma once
// `charanim studio`: a local web page to animate a picture (studio_server.hpp), served from the
// binary itself until SIGINT or SIGTERM.

#include <string>

#include <CLI/CLI.hpp>

#include "charanim/io/image_io.hpp"

namespace charanim::cli {

struct StudioCli {
  std::string host = "127.0.0.1";
  int port = 8765;
  int max_upload_mib = 64;
  int jobs = 1;
  ReadOptions read;
};

CLI::App* setup_studio(CLI::App& app, StudioCli& cli);
// Serves until a signal; 0 once stopped cleanly. Throws charanim::Error when it cannot listen.
int run_studio(const StudioCli& cli);

}  // namespace charanim::cli
