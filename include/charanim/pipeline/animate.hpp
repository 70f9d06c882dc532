#pragma once
// The end-to-end `animate` job: read → extract → key poses → correspond → fit → render → encode.
// The CLI parses arguments into AnimateOptions and calls animate_file(); nothing else.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "charanim/core/progress.hpp"
#include "charanim/correspond/correspondence.hpp"
#include "charanim/correspond/moving_part.hpp"
#include "charanim/extract/extract.hpp"
#include "charanim/io/animation_writer.hpp"
#include "charanim/io/image_io.hpp"
#include "charanim/pipeline/memory_budget.hpp"
#include "charanim/pipeline/report.hpp"
#include "charanim/pipeline/schedule.hpp"
#include "charanim/regression/erbf.hpp"
#include "charanim/regression/loess.hpp"
#include "charanim/render/background.hpp"
#include "charanim/warp/deformer.hpp"
#include "charanim/warp/fold_guard.hpp"
#include "charanim/warp/inverse_map.hpp"

namespace charanim {

struct AnimateOptions {
  ReadOptions read;                     // pixel limit
  MemoryOptions memory;                 // peak-memory budget, checked once the picture is read
  ExtractOptions extract;               // character extraction
  PartOptions part;                     // the moving part of mirror key poses
  FaceOptions face;                     // dlib's faces and landmarks (auto part, two pictures)
  std::filesystem::path second_pose;    // a second picture of the character; empty = mirror
  std::filesystem::path handles;        // handles JSON for a handle-driven key pose; empty = none
  CorrespondOptions correspond;         // anchors
  DeformerKind warp = DeformerKind::erbf;  // the displacement model (--warp)
  ErbfOptions fit;                      // erbf / rbf fields A → B and B → A (shape from `warp`)
  MlsOptions mls;                       // mls-* fields (transform from `warp`)
  TpsOptions tps;                       // tps fields
  bool detail = true;                   // LOESS detail field over the shape field (--no-detail: off)
  LoessOptions loess;                   // the detail field
  FoldRepairOptions folds;              // fold prevention of both fields
  InverseMapOptions inverse;            // rendering of forward warps
  BackgroundOptions background;         // the plate behind the character
  Schedule schedule;                    // frame count and rate
  WriterOptions writer;                 // encoder settings
  std::optional<OutputFormat> format;   // nullopt = from the output's extension
  std::uint64_t seed = 1;               // seed for every random choice
  std::filesystem::path flow_out;       // write D_AB here as a Middlebury .flo; empty = no
  std::optional<std::string> validate() const;
};

// A --part value: "auto", "whole", "x,y,w,h", or a mask picture's path (read here: its alpha
// channel if it has one, else its grey level; ≥ 128 = part). Throws charanim::Error.
PartOptions part_from_argument(const std::string& value, const ReadOptions& read = {});

// Animates the character of one picture into `output`. Throws charanim::Error.
AnimateReport animate_file(const std::filesystem::path& input, const std::filesystem::path& output,
                           const AnimateOptions& options, Progress& progress);

}  // namespace charanim
