#pragma once
// The end-to-end `animate` job: read → extract → key poses → correspond → fit → render → encode.
// The CLI parses arguments into AnimateOptions and calls animate_file(); nothing else.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "charanim/core/progress.hpp"
#include "charanim/correspond/silhouette_match.hpp"
#include "charanim/extract/extract.hpp"
#include "charanim/io/animation_writer.hpp"
#include "charanim/io/image_io.hpp"
#include "charanim/pipeline/report.hpp"
#include "charanim/pipeline/schedule.hpp"
#include "charanim/regression/erbf.hpp"
#include "charanim/render/background.hpp"
#include "charanim/warp/inverse_map.hpp"

namespace charanim {

struct AnimateOptions {
  ReadOptions read;                     // pixel limit
  ExtractOptions extract;               // character extraction
  SilhouetteMatchOptions correspond;    // anchors
  ErbfOptions fit;                      // displacement fields A → B and B → A
  InverseMapOptions inverse;            // rendering of forward warps
  BackgroundOptions background;         // the plate behind the character
  Schedule schedule;                    // frame count and rate
  WriterOptions writer;                 // encoder settings
  std::optional<OutputFormat> format;   // nullopt = from the output's extension
  std::uint64_t seed = 1;               // seed for every random choice
  std::optional<std::string> validate() const;
};

// Animates the character of one picture into `output`. Throws charanim::Error.
AnimateReport animate_file(const std::filesystem::path& input, const std::filesystem::path& output,
                           const AnimateOptions& options, Progress& progress);

}  // namespace charanim
