#include "charanim/extract/overlay.hpp"

#include <algorithm>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace charanim {

namespace {

// A well-spread colour for label k (golden-ratio hue steps), BGR.
cv::Vec3b label_colour(int k) {
  const double hue = std::fmod(k * 0.618033988749895, 1.0) * 180.0;
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 200, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

}  // namespace

cv::Mat extraction_overlay(const Image& image, const Matte& matte) {
  cv::Mat out = image.bgr.clone();
  const cv::Mat inside = matte.alpha >= 128;
  // Dim the background.
  cv::Mat dim;
  cv::addWeighted(out, 0.45, cv::Mat(out.size(), out.type(), cv::Scalar(0, 0, 0)), 0.55, 0, dim);
  dim.copyTo(out, ~inside);
  // Tint each region inside the character.
  if (!matte.regions.empty()) {
    for (int y = 0; y < out.rows; ++y) {
      const int* r = matte.regions.ptr<int>(y);
      cv::Vec3b* p = out.ptr<cv::Vec3b>(y);
      for (int x = 0; x < out.cols; ++x) {
        if (r[x] <= 0) continue;
        const cv::Vec3b c = label_colour(r[x]);
        for (int k = 0; k < 3; ++k) p[x][k] = static_cast<std::uint8_t>((p[x][k] + c[k]) / 2);
      }
    }
  }
  const int thick = std::max(1, std::max(out.cols, out.rows) / 300);
  if (matte.summary.working_box.area() > 0) {
    cv::rectangle(out, matte.summary.working_box, cv::Scalar(0, 220, 255), thick, cv::LINE_AA);
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(inside.clone(), contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  cv::drawContours(out, contours, -1, cv::Scalar(0, 0, 0), thick + 2, cv::LINE_AA);
  cv::drawContours(out, contours, -1, cv::Scalar(255, 255, 255), thick, cv::LINE_AA);
  return out;
}

}  // namespace charanim
