#include "charanim/warp/inverse_map.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

cv::Mat inverse_warp_map(const cv::Mat& displacement, double t, const InverseMapOptions& options) {
  CHARANIM_ASSERT(displacement.type() == CV_32FC2 && options.lattice_step >= 1);
  const cv::Size size = displacement.size();
  const int step = options.lattice_step;
  const int gw = (size.width - 1 + step - 1) / step + 1;
  const int gh = (size.height - 1 + step - 1) / step + 1;
  const float tf = static_cast<float>(t);
  cv::Mat lattice(gh, gw, CV_32FC2);
  cv::parallel_for_(cv::Range(0, gh), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      for (int i = 0; i < gw; ++i) {
        const float qx = static_cast<float>(i * step), qy = static_cast<float>(j * step);
        float x = qx, y = qy;
        for (int k = 0; k < options.iterations; ++k) {
          const cv::Vec2f d = sample_field(displacement, x, y);
          x = qx - tf * d[0];
          y = qy - tf * d[1];
        }
        lattice.at<cv::Vec2f>(j, i) = cv::Vec2f(x, y);
      }
    }
  });
  // The lattice holds the map at q = (i·step, j·step); interpolate to every pixel.
  cv::Mat map(size, CV_32FC2);
  const float inv = 1.0f / static_cast<float>(step);
  cv::parallel_for_(cv::Range(0, size.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      cv::Vec2f* out = map.ptr<cv::Vec2f>(y);
      for (int x = 0; x < size.width; ++x) out[x] = sample_field(lattice, x * inv, y * inv);
    }
  });
  return map;
}

cv::Mat remap_layer(const cv::Mat& layer, const cv::Mat& map) {
  CHARANIM_ASSERT(map.type() == CV_32FC2);
  cv::Mat fixed, fraction;
  cv::convertMaps(map, cv::noArray(), fixed, fraction, CV_16SC2);
  cv::Mat out;
  cv::remap(layer, out, fixed, fraction, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace charanim
