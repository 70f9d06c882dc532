#pragma once
// Character extraction (paper §4).
//
// FIRST FORM: this stage uses the input's alpha channel when it has a meaningful one, or else a
// fully automatic GrabCut seeded from the bounding box of the pixels unlike the picture's border
// colours. The paper's level-set-based GrabCut (Chan–Vese regions → box → region constraints →
// GrabCut again) replaces the box finder in a later revision; `Matte::regions` is then filled.

#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "charanim/core/image.hpp"

namespace charanim {

struct Matte {
  cv::Mat alpha;        // CV_8UC1, full size, soft edge
  cv::Mat regions;      // CV_32SC1 region labels inside the character (0 = none); may be empty
  cv::Rect box;         // bounding box of the character (alpha ≥ 128)
  std::string source;   // "alpha-channel" or "grabcut-auto-box"
};

struct ExtractOptions {
  int working_size = 400;            // long side, in pixels, at which GrabCut runs
  int grabcut_iterations = 5;        // GrabCut iterations
  double border_band = 0.02;         // border band (fraction of the short side) that models background
  double unlike_distance = 18.0;     // Lab distance from every border colour that marks a pixel foreground
  int border_clusters = 6;           // k-means clusters of the border colours
  double min_area_fraction = 0.002;  // ignore foreground blobs smaller than this share of the picture
  std::uint64_t seed = 1;            // seed for GrabCut's k-means
  std::optional<std::string> validate() const;
};

// Finds the character. Throws Error(nothing_to_animate) when the picture has none (uniform,
// fully transparent, or no blob unlike its border).
Matte extract_character(const Image& image, const ExtractOptions& options = {});

}  // namespace charanim
