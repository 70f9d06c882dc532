#include "charanim/extract/extract.hpp"

#include <gtest/gtest.h>

#include "charanim/core/error.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

double iou(const cv::Mat& a, const cv::Mat& b) {
  const cv::Mat pa = a >= 128, pb = b >= 128;
  const double inter = cv::countNonZero(pa & pb), uni = cv::countNonZero(pa | pb);
  return uni > 0 ? inter / uni : 0;
}

TEST(Extract, SyntheticCharacterOnTexturedBackground) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte m = extract_character(Image{c.bgr, cv::Mat()});
  EXPECT_EQ(m.alpha.size(), c.bgr.size());
  EXPECT_GE(iou(m.alpha, c.mask), 0.9);
}

TEST(Extract, AlphaChannelPassesThroughUnchanged) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte m = extract_character(Image{c.bgr, c.mask});
  EXPECT_EQ(cv::norm(m.alpha, c.mask, cv::NORM_INF), 0);
  EXPECT_EQ(m.source, "alpha-channel");
}

TEST(Extract, UniformPictureHasNothingToAnimate) {
  cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(200, 180, 160));
  try {
    extract_character(Image{flat, cv::Mat()});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::nothing_to_animate);
  }
}

TEST(Extract, FullyTransparentPictureHasNothingToAnimate) {
  cv::Mat bgr(50, 50, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat alpha(50, 50, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(extract_character(Image{bgr, alpha}), Error);
}

TEST(Extract, Deterministic) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte a = extract_character(Image{c.bgr, cv::Mat()});
  const Matte b = extract_character(Image{c.bgr, cv::Mat()});
  EXPECT_EQ(cv::norm(a.alpha, b.alpha, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace charanim
