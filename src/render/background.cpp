#include "charanim/render/background.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

cv::Mat inpaint_background(const cv::Mat& bgr, const cv::Mat& alpha, const BackgroundOptions& o) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && alpha.type() == CV_8UC1 && alpha.size() == bgr.size());
  const int long_side = std::max(bgr.cols, bgr.rows);
  const int grow = std::max(1, static_cast<int>(std::lround(o.hole_grow * long_side)));
  cv::Mat hole;
  cv::dilate(alpha > 0, hole, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * grow + 1, 2 * grow + 1}));

  const double scale = std::min(1.0, static_cast<double>(o.working_size) / long_side);
  cv::Mat small, small_hole, filled;
  cv::resize(bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::resize(hole, small_hole, small.size(), 0, 0, cv::INTER_NEAREST);
  cv::dilate(small_hole, small_hole, cv::Mat());
  cv::inpaint(small, small_hole, filled, o.inpaint_radius, cv::INPAINT_TELEA);
  cv::Mat up;
  cv::resize(filled, up, bgr.size(), 0, 0, cv::INTER_CUBIC);

  // Feather the seam: blend the filled plate in over a soft version of the hole.
  cv::Mat soft;
  hole.convertTo(soft, CV_32F, 1.0 / 255.0);
  const int k = 2 * grow + 1;
  cv::GaussianBlur(soft, soft, cv::Size(k, k), 0);
  cv::Mat plate(bgr.size(), CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* s = bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* f = up.ptr<cv::Vec3b>(y);
    const float* w = soft.ptr<float>(y);
    const std::uint8_t* a = alpha.ptr<std::uint8_t>(y);
    cv::Vec3b* out = plate.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const float wx = a[x] > 0 ? 1.0f : w[x];  // fully filled under the character itself
      for (int c = 0; c < 3; ++c) {
        out[x][c] = cv::saturate_cast<std::uint8_t>(s[x][c] * (1 - wx) + f[x][c] * wx);
      }
    }
  }
  return plate;
}

}  // namespace charanim
