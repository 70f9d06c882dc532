#pragma once
// Quality measures of METRICS.md ("Deformation").

#include <span>

#include <opencv2/core.hpp>

namespace charanim {

// Mean absolute luminance difference (0–255) between two premultiplied BGRA layers over the
// pixels where both have alpha ≥ 128; nullopt-like −1 when no pixel qualifies.
double layer_ghosting(const cv::Mat& a_premultiplied, const cv::Mat& b_premultiplied);

// Fraction of the pixels in `inside` (CV_8UC1, non-zero = counted) where the Jacobian
// determinant of x ↦ x + t·D(x) is ≤ 0, worst over the given t. D is CV_32FC2.
double foldover_fraction(const cv::Mat& displacement, const cv::Mat& inside,
                         std::span<const double> times);

// Largest mean absolute difference between consecutive frames over the median one (temporal
// jump); frames are summarised by `frame_differences`, one value per consecutive pair.
double temporal_jump(std::span<const double> frame_differences);

// Mean absolute difference of two same-size 8-bit pictures, over all channels.
double mean_abs_difference(const cv::Mat& a, const cv::Mat& b);

}  // namespace charanim
