#pragma once
// `charanim extract`: the character's matte, and pictures and a report of how it was found.

#include <string>

#include <CLI/CLI.hpp>

#include "charanim/extract/extract.hpp"
#include "charanim/face/landmarks.hpp"
#include "charanim/io/image_io.hpp"

namespace charanim::cli {

struct ExtractCli {
  std::string input;
  std::string output;
  std::string overlay;
  std::string report;
  std::string rect;
  std::string mask;
  std::string config;
  bool quiet = false;
  ReadOptions read;
  ExtractOptions options;
  FaceOptions face;  // dlib's faces guide the extraction (--face-model)
};

// Registers the subcommand and its flags on `app`; values land in `cli`.
CLI::App* setup_extract(CLI::App& app, ExtractCli& cli);
// Runs it; throws charanim::Error.
int run_extract(ExtractCli& cli);

// Loads a user mask (any picture; grey level ≥ 128 = character) for `--mask`. Throws Error(input).
cv::Mat read_hint_mask(const std::string& path, const ReadOptions& read);

}  // namespace charanim::cli
