#include "charanim/extract/grabcut_refine.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

namespace charanim {
namespace {

// A head (disc) parted from a body (box) by a gap, a far-off blob, and a speck beside the body.
cv::Mat split_character() {
  cv::Mat m(200, 200, CV_8U, cv::Scalar(0));
  cv::circle(m, {100, 50}, 30, cv::Scalar(255), cv::FILLED);        // head, ~2,800 px
  cv::rectangle(m, {70, 86}, {130, 180}, cv::Scalar(255), cv::FILLED);  // body, 5,795 px, 5 px below
  cv::rectangle(m, {180, 10}, {195, 40}, cv::Scalar(255), cv::FILLED);  // far-off blob, 50 px away
  cv::rectangle(m, {134, 120}, {136, 122}, cv::Scalar(255), cv::FILLED);  // speck, 9 px
  return m;
}

TEST(GrabCutPieces, NearbyLargePiecesJoinTheLargest) {
  const cv::Mat m = split_character();
  const cv::Mat kept = character_pieces(m, 0.1, 0.04);  // gap 8 px
  EXPECT_EQ(kept.at<std::uint8_t>(50, 100), 255);   // head
  EXPECT_EQ(kept.at<std::uint8_t>(150, 100), 255);  // body
  EXPECT_EQ(kept.at<std::uint8_t>(25, 187), 0);     // far-off blob
  EXPECT_EQ(kept.at<std::uint8_t>(121, 135), 0);    // speck: below piece_fraction
}

TEST(GrabCutPieces, FractionOneKeepsOnlyTheLargest) {
  const cv::Mat kept = character_pieces(split_character(), 1.0, 0.04);
  EXPECT_EQ(kept.at<std::uint8_t>(50, 100), 0);
  EXPECT_EQ(kept.at<std::uint8_t>(150, 100), 255);
}

TEST(GrabCutPieces, APieceJoinsThroughAnother) {
  cv::Mat m(100, 300, CV_8U, cv::Scalar(0));
  cv::rectangle(m, {0, 20}, {99, 80}, cv::Scalar(255), cv::FILLED);     // largest
  cv::rectangle(m, {105, 30}, {150, 70}, cv::Scalar(255), cv::FILLED);  // near the largest
  cv::rectangle(m, {156, 30}, {200, 70}, cv::Scalar(255), cv::FILLED);  // near the second only
  const cv::Mat kept = character_pieces(m, 0.1, 0.03);               // gap 9 px
  EXPECT_EQ(kept.at<std::uint8_t>(50, 180), 255);
}

TEST(GrabCutPieces, EmptyMaskIsNothingToAnimate) {
  try {
    (void)character_pieces(cv::Mat(50, 50, CV_8U, cv::Scalar(0)), 0.1, 0.04);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::nothing_to_animate);
  }
}

TEST(GrabCutHoles, SmallEnclosedHolesAreFilledLargeOnesAndOpenGapsStay) {
  cv::Mat m(200, 200, CV_8U, cv::Scalar(0));
  cv::rectangle(m, {20, 20}, {180, 180}, cv::Scalar(255), cv::FILLED);  // 25,921 px
  cv::circle(m, {60, 60}, 8, cv::Scalar(0), cv::FILLED);                // eye: ~200 px, filled
  cv::rectangle(m, {90, 90}, {150, 150}, cv::Scalar(0), cv::FILLED);   // 3,721 px: > 2 %, stays
  cv::rectangle(m, {0, 170}, {100, 175}, cv::Scalar(0), cv::FILLED);   // notch open to the frame
  const cv::Mat out = without_small_holes(m, 0.02);
  EXPECT_EQ(out.at<std::uint8_t>(60, 60), 255);
  EXPECT_EQ(out.at<std::uint8_t>(120, 120), 0);
  EXPECT_EQ(out.at<std::uint8_t>(172, 50), 0);
  EXPECT_EQ(cv::countNonZero(without_small_holes(m, 0.0) != m), 0);
}

TEST(GrabCutRefine, PieceAndHoleOptionsAreValidated) {
  GrabCutRefineOptions o;
  EXPECT_FALSE(o.validate());
  o.piece_fraction = 1.5;
  EXPECT_TRUE(o.validate());
  o = {};
  o.piece_gap = -0.1;
  EXPECT_TRUE(o.validate());
  o = {};
  o.hole_fraction = 0.9;
  EXPECT_TRUE(o.validate());
}

}  // namespace
}  // namespace charanim
