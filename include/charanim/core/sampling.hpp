#pragma once
// Bilinear sampling of dense fields (conventions of core/image.hpp: pixel centres at integers).

#include <algorithm>
#include <cstdint>

#include <opencv2/core.hpp>

namespace charanim {

// Samples a CV_32FC2 field bilinearly at (x, y), replicating the border. Inline: it is the
// inner loop of the inverse maps.
inline cv::Vec2f sample_field(const cv::Mat& field, float x, float y) {
  const int w = field.cols, h = field.rows;
  x = std::clamp(x, 0.0f, static_cast<float>(w - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(h - 1));
  const int x0 = std::min(static_cast<int>(x), std::max(0, w - 2));
  const int y0 = std::min(static_cast<int>(y), std::max(0, h - 2));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const float fx = x - x0, fy = y - y0;
  const cv::Vec2f* r0 = field.ptr<cv::Vec2f>(y0);
  const cv::Vec2f* r1 = field.ptr<cv::Vec2f>(y1);
  return (r0[x0] * (1 - fx) + r0[x1] * fx) * (1 - fy) + (r1[x0] * (1 - fx) + r1[x1] * fx) * fy;
}

// Bilinear sample of a CV_8UC1 image at (x, y), clamped to the image.
inline float sample_grey(const cv::Mat& grey, float x, float y) {
  const int w = grey.cols, h = grey.rows;
  x = std::clamp(x, 0.0f, static_cast<float>(w - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(h - 1));
  const int x0 = std::min(static_cast<int>(x), std::max(0, w - 2));
  const int y0 = std::min(static_cast<int>(y), std::max(0, h - 2));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const float fx = x - x0, fy = y - y0;
  const std::uint8_t* r0 = grey.ptr<std::uint8_t>(y0);
  const std::uint8_t* r1 = grey.ptr<std::uint8_t>(y1);
  return (r0[x0] * (1 - fx) + r0[x1] * fx) * (1 - fy) + (r1[x0] * (1 - fx) + r1[x1] * fx) * fy;
}

}  // namespace charanim
