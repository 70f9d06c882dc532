#pragma once
// Correspondences between the silhouettes of two key poses.
//
// FIRST FORM: only the outer silhouette. A's silhouette is resampled at even arc length; B's is
// traced and resampled the same way, both are put in the same direction of travel, and B's
// samples are cyclically shifted to best fit A's (least squares). A ring of identity anchors
// outside the character keeps its surroundings still. Feature blocks, Tchebichef moments and
// inner region contours (paper §5.2) come in the correspondence stage proper.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "charanim/contour/contour.hpp"
#include "charanim/core/anchors.hpp"
#include "charanim/correspond/keypose.hpp"

namespace charanim {

struct SilhouetteMatchOptions {
  double spacing = 4.0;          // arc length between silhouette samples, in pixels
  int min_samples = 64;          // at least this many silhouette samples
  int max_samples = 600;         // at most this many
  int smoothing_radius = 2;      // moving-average radius applied to the traced contour
  double ring_distance = 0.12;   // identity ring distance outside the character, × part size
  double ring_spacing = 12.0;    // arc length between ring samples, in pixels
  double ring_weight = 0.5;      // confidence of ring anchors (silhouette anchors have 1)
  std::optional<std::string> validate() const;
};

// Index shift s minimising Σ_i ‖a_i − b_{(i+s) mod n}‖² for two closed sample lists of equal
// length (the cyclic alignment). Both must run in the same direction.
int best_cyclic_shift(const Contour& a, const Contour& b);

// Anchors A → B for a pair of key poses.
Anchors match_silhouettes(const KeyPoses& poses, const SilhouetteMatchOptions& options = {});

}  // namespace charanim
