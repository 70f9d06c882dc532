#include "charanim/core/image.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

cv::Mat to_bgra(const cv::Mat& bgr, const cv::Mat& alpha) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3);
  cv::Mat a = alpha.empty() ? cv::Mat(bgr.size(), CV_8UC1, cv::Scalar(255)) : alpha;
  CHARANIM_ASSERT(a.type() == CV_8UC1 && a.size() == bgr.size());
  cv::Mat out;
  const cv::Mat planes[] = {bgr, a};
  int from_to[] = {0, 0, 1, 1, 2, 2, 3, 3};
  out.create(bgr.size(), CV_8UC4);
  cv::mixChannels(planes, 2, &out, 1, from_to, 4);
  return out;
}

cv::Mat luminance(const cv::Mat& colour) {
  CHARANIM_ASSERT(colour.depth() == CV_8U && (colour.channels() == 3 || colour.channels() == 4));
  cv::Mat grey;
  cv::cvtColor(colour, grey, colour.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  cv::Mat out;
  grey.convertTo(out, CV_32F);
  return out;
}

cv::Mat to_lab(const cv::Mat& bgr) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3);
  // sRGB transfer curve, inverted, for each 8-bit value.
  static const std::array<float, 256> linear = [] {
    std::array<float, 256> t{};
    for (int v = 0; v < 256; ++v) {
      const double c = v / 255.0;
      t[static_cast<std::size_t>(v)] =
          static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return t;
  }();
  // Linear sRGB → XYZ (D65), each row divided by the white point's Xn, Yn = 1, Zn.
  constexpr float kXn = 0.950456f, kZn = 1.088754f;
  constexpr float m[3][3] = {{0.412453f / kXn, 0.357580f / kXn, 0.180423f / kXn},
                             {0.212671f, 0.715160f, 0.072169f},
                             {0.019334f / kZn, 0.119193f / kZn, 0.950227f / kZn}};
  constexpr float kEpsilon = 0.008856f;
  auto f = [](float t) { return t > kEpsilon ? std::cbrt(t) : 7.787f * t + 16.0f / 116.0f; };
  cv::Mat lab(bgr.size(), CV_32FC3);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
    cv::Vec3f* out = lab.ptr<cv::Vec3f>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const float b = linear[in[x][0]], g = linear[in[x][1]], r = linear[in[x][2]];
      const float X = m[0][0] * r + m[0][1] * g + m[0][2] * b;
      const float Y = m[1][0] * r + m[1][1] * g + m[1][2] * b;
      const float Z = m[2][0] * r + m[2][1] * g + m[2][2] * b;
      const float fx = f(X), fy = f(Y), fz = f(Z);
      out[x] = cv::Vec3f(Y > kEpsilon ? 116.0f * fy - 16.0f : 903.3f * Y, 500.0f * (fx - fy),
                         200.0f * (fy - fz));
    }
  }
  return lab;
}

cv::Mat resize_mask(const cv::Mat& mask, cv::Size size) {
  CHARANIM_ASSERT(mask.type() == CV_8UC1);
  if (mask.size() == size) return (mask > 0) & 255;
  cv::Mat f;
  cv::Mat(mask > 0).convertTo(f, CV_32F, 1.0 / 255.0);
  cv::resize(f, f, size, 0, 0, cv::INTER_LINEAR);
  return f >= 0.5f;
}

cv::Mat within_distance(const cv::Mat& mask, double r) {
  CHARANIM_ASSERT(mask.type() == CV_8UC1);
  if (cv::countNonZero(mask) == 0) return cv::Mat(mask.size(), CV_8U, cv::Scalar(0));
  cv::Mat distance;  // to the nearest pixel of the mask
  cv::distanceTransform(mask == 0, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  return distance <= r;
}

cv::Mat near_both_labels(const cv::Mat& hard, int r) {
  CHARANIM_ASSERT(hard.type() == CV_8UC1 && r >= 0);
  const cv::Mat se = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
  std::vector<int> half(static_cast<std::size_t>(2 * r + 1), -1);  // per row of se: −1 = empty
  for (int i = 0; i < se.rows; ++i)
    for (int j = 0; j < se.cols; ++j)
      if (se.at<std::uint8_t>(i, j)) {
        half[static_cast<std::size_t>(i)] = r - j;  // the element is symmetric about its centre
        break;
      }
  const int W = hard.cols, H = hard.rows;
  cv::Mat prefix(H, W + 1, CV_32S);  // non-zero pixels in row y before column x
  for (int y = 0; y < H; ++y) {
    int* c = prefix.ptr<int>(y);
    const std::uint8_t* h = hard.ptr<std::uint8_t>(y);
    c[0] = 0;
    for (int x = 0; x < W; ++x) c[x + 1] = c[x] + (h[x] != 0);
  }
  cv::Mat out = within_distance(hard, r + 1) & within_distance(hard == 0, r + 1);
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      std::uint8_t* o = out.ptr<std::uint8_t>(y);
      for (int x = 0; x < W; ++x) {
        if (!o[x]) continue;
        bool fg = false, bg = false;
        for (int dy = -r; dy <= r && !(fg && bg); ++dy) {
          const int yy = y + dy, w = half[static_cast<std::size_t>(dy + r)];
          if (yy < 0 || yy >= H || w < 0) continue;
          const int x0 = std::max(0, x - w), x1 = std::min(W - 1, x + w);
          const int* c = prefix.ptr<int>(yy);
          const int n = c[x1 + 1] - c[x0];
          fg = fg || n > 0;
          bg = bg || n < x1 - x0 + 1;
        }
        o[x] = fg && bg ? 255 : 0;
      }
    }
  });
  return out;
}

bool is_constant(const cv::Mat& alpha, int value) {
  CHARANIM_ASSERT(alpha.type() == CV_8UC1);
  double lo = 0, hi = 0;
  cv::minMaxLoc(alpha, &lo, &hi);
  return static_cast<int>(lo) == value && static_cast<int>(hi) == value;
}

}  // namespace charanim
