#pragma once
// Image conventions, stated once for the whole library.
//
// * Colour pictures are cv::Mat CV_8UC3 in OpenCV's BGR order. Layers that carry coverage are
//   CV_8UC4 BGRA with straight (not premultiplied) alpha.
// * Masks and mattes are CV_8UC1, 0 = outside, 255 = inside; values between are soft coverage.
// * Displacement fields are CV_32FC2 in pixels, channel 0 = dx, channel 1 = dy.
// * Coordinates: x to the right, y down, origin at the centre of the top-left pixel, so pixel
//   (c, r) has its centre at (x, y) = (c, r). Geometry uses Eigen::Vector2d (x, y).
// * Sampling outside the picture uses the replicated border unless a function says otherwise.
// * No function returns a cv::Mat that shares the caller's buffer unless its name says so.

#include <opencv2/core.hpp>

namespace charanim {

// A picture as read: 8-bit BGR plus an optional alpha (empty when the file has none).
struct Image {
  cv::Mat bgr;    // CV_8UC3
  cv::Mat alpha;  // CV_8UC1 or empty
  int orientation = 1;  // the file's EXIF orientation (1–8), already applied to bgr and alpha

  bool has_alpha() const { return !alpha.empty(); }
  cv::Size size() const { return bgr.size(); }
  int width() const { return bgr.cols; }
  int height() const { return bgr.rows; }
};

// BGR + alpha → BGRA (alpha 255 everywhere when `alpha` is empty). Always a new buffer.
cv::Mat to_bgra(const cv::Mat& bgr, const cv::Mat& alpha);

// Rec. 601 luma in [0, 255] as CV_32F, from BGR or BGRA.
cv::Mat luminance(const cv::Mat& colour);

// CIE L*a*b* (D65, sRGB primaries and transfer curve, as OpenCV's COLOR_BGR2Lab) of an 8-bit
// BGR picture as CV_32FC3 in its own units: L 0–100, a and b about −128…127. Written here because
// OpenCV's conversion fills large lookup tables on first use, which a one-picture command would
// pay on every run.
cv::Mat to_lab(const cv::Mat& bgr);

// A hard mask (CV_8UC1, 0 / non-zero) at another size: the mask as 0 / 1 interpolated bilinearly,
// then ≥ ½ — a smooth boundary, where nearest-neighbour scaling would make it a staircase of the
// small mask's pixels. Returns 0 / 255; a copy when the size is the mask's own.
cv::Mat resize_mask(const cv::Mat& mask, cv::Size size);

// The pixels within Euclidean distance `r` of a non-zero pixel of `mask` (CV_8UC1), the mask's
// own included: its dilation by a disc of radius r, in time linear in the pixels whatever r
// (exact distances, cv::distanceTransform with DIST_MASK_PRECISE; a dilation by an r-disc
// structuring element costs r rows per pixel, seconds at 12 megapixels). Returns 0 / 255.
cv::Mat within_distance(const cv::Mat& mask, double r);

// The pixels whose neighbourhood under OpenCV's elliptic structuring element of radius `r`
// (cv::getStructuringElement(MORPH_ELLIPSE, 2r + 1)) holds both labels of `hard` (CV_8UC1,
// 0 / 255): exactly cv::dilate(hard, se) != cv::erode(hard, se), without their cost of 2r + 1
// rows per pixel. The element lies within the disc of radius r + ½, so only pixels within r + 1
// of both labels (within_distance) are tested, each row by row of the element against prefix
// counts of the non-zero pixels along the picture's rows. Returns 0 / 255.
cv::Mat near_both_labels(const cv::Mat& hard, int r);

// True when every pixel of `alpha` equals `value`.
bool is_constant(const cv::Mat& alpha, int value);

}  // namespace charanim
