#pragma once
// The stages every job shares: read → extract → key poses → correspond. `animate`, `inspect` and
// `compare` start from the same Preparation so that they see the same poses and anchors.

#include <filesystem>
#include <optional>

#include "charanim/core/progress.hpp"
#include "charanim/correspond/correspondence.hpp"
#include "charanim/pipeline/animate.hpp"
#include "charanim/pipeline/report.hpp"

namespace charanim {

struct Preparation {
  Image image;                                  // the picture as read
  Matte matte;                                  // its character
  KeyPoses poses;                               // key poses A and B
  Anchors anchors;                              // A → B
  std::optional<Correspondence> correspondence; // the details (absent in handles mode)
};

// Runs the shared stages; fills the extraction, part, anchors and their timings in `report`.
// `output` is only used to refuse a second pose that is the output file.
Preparation prepare_poses(const std::filesystem::path& input, const std::filesystem::path& output,
                          const AnimateOptions& options, Progress& progress, AnimateReport& report);

// The same from a picture already read (a picture in memory); no memory budget is checked here.
Preparation prepare_poses(Image image, const std::filesystem::path& output,
                          const AnimateOptions& options, Progress& progress, AnimateReport& report);

}  // namespace charanim
