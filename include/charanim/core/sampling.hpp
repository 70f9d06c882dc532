#pragma once
// Bilinear sampling of dense fields (conventions of core/image.hpp: pixel centres at integers).

#include <algorithm>
#include <cstdint>

#include <opencv2/core.hpp>

namespace charanim {

// Samples an image of pixel type T bilinearly at (x, y), clamped to the image (the border
// replicated), as R. Inline: it is the inner loop of the inverse maps.
template <class T, class R = T> inline R sample_bilinear(const cv::Mat& image, float x, float y) {
  const int w = image.cols, h = image.rows;
  x = std::clamp(x, 0.0f, static_cast<float>(w - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(h - 1));
  const int x0 = std::min(static_cast<int>(x), std::max(0, w - 2));
  const int y0 = std::min(static_cast<int>(y), std::max(0, h - 2));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const float fx = x - x0, fy = y - y0;
  const T* r0 = image.ptr<T>(y0);
  const T* r1 = image.ptr<T>(y1);
  return (R(r0[x0]) * (1 - fx) + R(r0[x1]) * fx) * (1 - fy) +
         (R(r1[x0]) * (1 - fx) + R(r1[x1]) * fx) * fy;
}

// A CV_32FC2 field at (x, y).
inline cv::Vec2f sample_field(const cv::Mat& field, float x, float y) {
  return sample_bilinear<cv::Vec2f>(field, x, y);
}

// A CV_8UC1 image at (x, y), as a float grey level.
inline float sample_grey(const cv::Mat& grey, float x, float y) {
  return sample_bilinear<std::uint8_t, float>(grey, x, y);
}

}  // namespace charanim
