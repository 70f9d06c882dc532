#pragma once
// Closed contours traced from masks and resampled at even arc length.

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace charanim {

// A closed polyline; point i joins point i+1 and the last joins the first. Points are (x, y).
using Contour = Eigen::MatrixX2d;

// The outer boundary of the largest connected piece of `mask` ≥ `threshold`, as traced by
// cv::findContours (pixel centres, no approximation). Empty when the mask is empty.
Contour trace_outer_contour(const cv::Mat& mask, int threshold = 128);

// `mask` ≥ `threshold` with everything inside its outer outlines filled (CV_8U 0/255): a hole —
// an eye white taken for background — is inside the silhouette.
cv::Mat filled_silhouette(const cv::Mat& mask, int threshold = 128);

// Perimeter of a closed contour.
double perimeter(const Contour& contour);

// Twice the signed area (shoelace); > 0 when the points run clockwise on screen (y down).
double signed_area2(const Contour& contour);

// `count` points at even arc length along the closed contour, starting at its first point.
Contour resample_closed(const Contour& contour, int count);

// Circular moving average over 2·radius + 1 points (light smoothing before resampling).
Contour smooth_closed(const Contour& contour, int radius);

// Index shift s minimising Σ_i ‖a_i − b_{(i+s) mod n}‖² for two closed sample lists of equal
// length (the cyclic alignment). Both must run in the same direction.
int best_cyclic_shift(const Contour& a, const Contour& b);

}  // namespace charanim
