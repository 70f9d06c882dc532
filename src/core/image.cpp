#include "charanim/core/image.hpp"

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

bool is_constant(const cv::Mat& alpha, int value) {
  CHARANIM_ASSERT(alpha.type() == CV_8UC1);
  double lo = 0, hi = 0;
  cv::minMaxLoc(alpha, &lo, &hi);
  return static_cast<int>(lo) == value && static_cast<int>(hi) == value;
}

}  // namespace charanim
