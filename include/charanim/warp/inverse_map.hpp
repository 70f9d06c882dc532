#pragma once
// Forward warps rendered by backward sampling. A layer moved by x ↦ x + t·D(x) is drawn by
// finding, for every output pixel q, the source x with x + t·D(x) = q, then sampling there.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "charanim/core/sampling.hpp"

namespace charanim {

struct InverseMapOptions {
  int lattice_step = 4;  // the inverse is solved on a lattice of this many pixels, then upsampled
  std::optional<std::string> validate() const;
};

// Buffers one renderer reuses from frame to frame (no allocation, no page faults per frame).
struct WarpScratch {
  cv::Mat lattice, full, fixed, fraction;
};

// Absolute source positions (CV_32FC2, x then y) for the forward warp by t·D, D CV_32FC2.
// Solves x = q − t·D(x) by fixed-point iteration (it contracts while t·‖∇D‖ < 1, which holds for
// fold-free fields; a dozen steps at most, stopping once a step no longer moves x visibly) on a
// coarse lattice and interpolates bilinearly to full size (cv::resize of a
// lattice at cell centres, which is exactly bilinear interpolation between lattice points).
cv::Mat inverse_warp_map(const cv::Mat& displacement, double t, const InverseMapOptions& options = {});

// The same for the output pixels of `roi` only: the map is roi.size(), its values absolute
// source positions in the whole field. With `scratch`, the map is a view into scratch->full.
cv::Mat inverse_warp_map(const cv::Mat& displacement, double t, const InverseMapOptions& options,
                         const cv::Rect& roi, WarpScratch* scratch = nullptr);

// Samples `layer` (any type) at `map` (from inverse_warp_map) with bilinear interpolation,
// transparent/zero outside. Uses fixed-point maps (cv::convertMaps to CV_16SC2).
cv::Mat remap_layer(const cv::Mat& layer, const cv::Mat& map);

// The same into `out` (map.size(), layer.type()), which is overwritten.
void remap_layer_into(const cv::Mat& layer, const cv::Mat& map, cv::Mat out,
                      WarpScratch* scratch = nullptr);

}  // namespace charanim
