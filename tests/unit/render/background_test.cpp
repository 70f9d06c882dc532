#include "charanim/render/background.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace charanim {
namespace {

struct Striped {
  cv::Mat bgr, alpha, hole;  // hole: the disc grown well past the hole's growth and the feathering
};

// Vertical stripes (6 px dark, 6 px light) with a disc character in the middle.
Striped striped() {
  Striped s;
  const cv::Size size(200, 160);
  s.bgr.create(size, CV_8UC3);
  for (int x = 0; x < size.width; ++x)
    s.bgr.col(x).setTo((x / 6) % 2 ? cv::Scalar(230, 220, 210) : cv::Scalar(40, 50, 60));
  s.alpha = cv::Mat::zeros(size, CV_8UC1);
  cv::circle(s.alpha, {100, 80}, 30, 255, cv::FILLED);
  s.bgr.setTo(cv::Scalar(0, 0, 255), s.alpha);  // the character: red
  s.hole = cv::Mat::zeros(size, CV_8UC1);
  cv::circle(s.hole, {100, 80}, 40, 255, cv::FILLED);
  return s;
}

double stddev_inside(const cv::Mat& bgr, const cv::Mat& region) {
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::Scalar mean, dev;
  cv::meanStdDev(grey, mean, dev, region);
  return dev[0];
}

TEST(InpaintBackground, LeavesThePictureAloneAwayFromTheCharacter) {
  const Striped s = striped();
  for (const char* fill : {"exemplar", "telea"}) {
    BackgroundOptions o;
    o.fill = fill;
    const cv::Mat plate = inpaint_background(s.bgr, s.alpha, o);
    EXPECT_EQ(cv::norm(plate, s.bgr, cv::NORM_INF, s.hole == 0), 0) << fill;
    // No red left where the character was.
    cv::Mat channels[3];
    cv::split(plate, channels);
    double red = 0;
    cv::minMaxLoc(channels[2] - channels[1], nullptr, &red, nullptr, nullptr, s.alpha);
    EXPECT_LT(red, 60) << fill;
  }
}

TEST(InpaintBackground, ExemplarFillContinuesTheTextureWhereDiffusionSmearsIt) {
  const Striped s = striped();
  BackgroundOptions exemplar, telea;
  telea.fill = "telea";
  const double surroundings = stddev_inside(s.bgr, s.hole == 0);
  const double copied = stddev_inside(inpaint_background(s.bgr, s.alpha, exemplar), s.alpha);
  const double smeared = stddev_inside(inpaint_background(s.bgr, s.alpha, telea), s.alpha);
  EXPECT_GT(copied, 0.7 * surroundings) << "stripes carried into the hole";
  EXPECT_GT(copied, 1.5 * smeared);
}

TEST(InpaintBackground, RejectsAnUnknownFill) {
  BackgroundOptions o;
  o.fill = "blur";
  ASSERT_TRUE(o.validate().has_value());
  EXPECT_NE(o.validate()->find("fill"), std::string::npos);
}

}  // namespace
}  // namespace charanim
