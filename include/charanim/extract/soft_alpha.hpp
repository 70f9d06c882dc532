#pragma once
// A soft alpha band at the character's boundary, so it composites without a hard jagged edge.
//
// The hard matte (0/255, possibly upsampled from a coarse solve) is smoothed by a guided filter
// (He, Sun & Tang 2010; cv::ximgproc::guidedFilter from OpenCV contrib) with the full-size colour
// picture as guide: the filtered coverage follows the picture's edges, which both snaps a coarse
// boundary to the true edge and gives mixed pixels intermediate values. Outside a band of
// twice the filter's radius around the boundary the matte stays exactly 0 or 255.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace charanim {

struct SoftAlphaOptions {
  double eps = 1e-3;       // guided-filter regularisation (colours in [0,1]); smaller follows edges more
  std::optional<std::string> validate() const;
};

// `hard`: CV_8U 0/255 at `guide`'s size; `guide`: CV_8UC3 full-size picture; `upsampling`:
// full size / size at which `hard` was solved (≥ 1). Returns the soft matte (CV_8U).
cv::Mat soft_alpha(const cv::Mat& hard, const cv::Mat& guide, double upsampling,
                   const SoftAlphaOptions& options = {});

}  // namespace charanim
