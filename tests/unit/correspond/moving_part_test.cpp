#include "charanim/correspond/moving_part.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "support/test_support.hpp"

#include "charanim/correspond/keypose.hpp"

namespace charanim {
namespace {

Eigen::Vector2d on_ellipse(const Eigen::Vector2d& centre, double rx, double ry, double degrees) {
  const double t = degrees * std::numbers::pi / 180.0;
  return centre + Eigen::Vector2d(rx * std::cos(t), -ry * std::sin(t));  // y down: +90° is up
}

// A drawn portrait: hair (an ellipse), a face on it, a neck and a body below, on a light
// background; the face's 68 landmarks sit on the drawn face (its jaw on the face's lower
// half-ellipse, the chin at y = kChin) and its box is 120 × 120 at (140, 120).
constexpr double kAxis = 200, kChin = 240, kFaceHeight = 120;

struct Portrait {
  cv::Mat bgr, alpha;
  Face face;
};

Face portrait_face(double dx, double dy) {
  Face face;
  FaceLandmarks& p = face.landmarks;
  const Eigen::Vector2d c(kAxis + dx, 170 + dy);
  for (int k = 0; k <= 16; ++k) p[k] = on_ellipse(c, 60, kChin - 170, 180.0 + 180.0 * k / 16.0);
  for (int k = 0; k < 5; ++k) {
    p[17 + k] = c + Eigen::Vector2d(-50 + 9 * k, -45);
    p[22 + k] = c + Eigen::Vector2d(14 + 9 * k, -45);
  }
  for (int k = 0; k < 4; ++k) p[27 + k] = c + Eigen::Vector2d(0, -35 + 10 * k);
  for (int k = 0; k < 5; ++k) p[31 + k] = c + Eigen::Vector2d(-10 + 5 * k, 10);
  for (int k = 0; k < 6; ++k) {
    p[36 + k] = on_ellipse(c + Eigen::Vector2d(-25, -25), 12, 5, 180 - 60 * k);
    p[42 + k] = on_ellipse(c + Eigen::Vector2d(25, -25), 12, 5, 180 - 60 * k);
  }
  for (int k = 0; k < 12; ++k)
    p[48 + k] = on_ellipse(c + Eigen::Vector2d(0, 35), 22, 8, 180 - 30 * k);
  for (int k = 0; k < 8; ++k)
    p[60 + k] = on_ellipse(c + Eigen::Vector2d(0, 35), 15, 3, 180 - 45 * k);
  face.box = cv::Rect2d(kAxis + dx - 60, 120 + dy, 120, kFaceHeight);
  face.score = 1;
  face.yaw_estimate = estimate_yaw(p);
  return face;
}

Portrait drawn_portrait() {
  Portrait p;
  p.bgr = cv::Mat(400, 400, CV_8UC3, cv::Scalar(230, 220, 210));
  p.alpha = cv::Mat::zeros(p.bgr.size(), CV_8UC1);
  const cv::Scalar hair(30, 50, 90), skin(140, 170, 220), shirt(160, 60, 40);
  const auto paint = [&](const cv::Mat& shape, const cv::Scalar& colour) {
    p.bgr.setTo(colour, shape);
    p.alpha.setTo(255, shape);
  };
  cv::Mat shape = cv::Mat::zeros(p.bgr.size(), CV_8UC1);
  cv::ellipse(shape, cv::Point(200, 150), cv::Size(90, 110), 0, 0, 360, 255, cv::FILLED);
  paint(shape, hair);
  shape.setTo(0);
  cv::rectangle(shape, cv::Rect(175, 200, 50, 110), 255, cv::FILLED);  // the neck
  paint(shape, skin);
  shape.setTo(0);
  cv::ellipse(shape, cv::Point(200, 170), cv::Size(60, 70), 0, 0, 360, 255, cv::FILLED);  // face
  paint(shape, skin);
  shape.setTo(0);
  cv::rectangle(shape, cv::Rect(90, 300, 220, 100), 255, cv::FILLED);  // the body
  paint(shape, shirt);
  // A pattern on the body and the neck so that no mirror of them agrees by chance.
  for (int x = 95; x < 305; x += 17)
    cv::line(p.bgr, {x, 300}, {x + 9, 399}, cv::Scalar(20, 200, 240), 3);
  cv::line(p.bgr, {180, 250}, {215, 290}, cv::Scalar(90, 110, 160), 2);
  p.face = portrait_face(0, 0);
  return p;
}

using test::matte_of;

TEST(HeadRegion, HoldsTheFaceAndHairAndNothingBelowTheChin) {
  const Portrait p = drawn_portrait();
  const Matte matte = matte_of(p.alpha);
  const HeadRegion head = head_region(p.bgr, matte, p.face, face_axis(p.face));
  ASSERT_FALSE(head.hard.empty());
  EXPECT_EQ(head.hard.at<std::uint8_t>(170, 200), 255) << "the face";
  EXPECT_EQ(head.hard.at<std::uint8_t>(50, 200), 255) << "the hair above the forehead";
  EXPECT_EQ(head.hard.at<std::uint8_t>(150, 120), 255) << "the hair beside the temple";
  // From 0.15 face heights below the chin down, nothing of the neck or body, feather included.
  const int below = static_cast<int>(std::ceil(kChin + 0.15 * kFaceHeight));
  EXPECT_EQ(cv::countNonZero(head.mask.rowRange(below, head.mask.rows)), 0);
  EXPECT_EQ(head.mask.at<std::uint8_t>(350, 200), 0) << "the body";
  // The soft mask only grows the hard one.
  EXPECT_EQ(cv::countNonZero(head.hard > head.mask), 0);
}

TEST(HeadRegion, HairFallingBesideTheFaceFadesOutDownToTheChin) {
  Portrait p = drawn_portrait();
  const cv::Rect strand(105, 150, 26, 150);  // hair hanging on the picture's left, to y = 300
  p.bgr(strand).setTo(cv::Scalar(30, 50, 90));
  p.alpha(strand).setTo(255);
  const HeadRegion head = head_region(p.bgr, matte_of(p.alpha), p.face, face_axis(p.face));
  const int x = 115;
  const auto cut = std::find_if(head.seam.begin(), head.seam.end(),
                                [&](const cv::Point& q) { return q.x == x; });
  ASSERT_NE(cut, head.seam.end());
  ASSERT_LT(cut->y, kChin - 20) << "beside the face the cut runs level with the ears";
  EXPECT_EQ(head.hard.at<std::uint8_t>(cut->y, x), 255);
  // Below the cut the weight falls steadily, is about half-way at half the way to the chin, and
  // nothing below the chin's height is head.
  for (int y = cut->y + 1; y <= kChin; ++y)
    EXPECT_LE(head.mask.at<std::uint8_t>(y, x), head.mask.at<std::uint8_t>(y - 1, x)) << y;
  const int middle = (cut->y + static_cast<int>(kChin)) / 2;
  EXPECT_NEAR(head.mask.at<std::uint8_t>(middle, x), 128, 40);
  EXPECT_EQ(cv::countNonZero(head.mask(cv::Rect(strand.x, kChin + 2, strand.width, 40))), 0);
}

TEST(HeadRegion, TheSeamRunsUnderTheJawOneRowPerColumn) {
  const Portrait p = drawn_portrait();
  const HeadRegion head = head_region(p.bgr, matte_of(p.alpha), p.face, face_axis(p.face));
  ASSERT_GT(head.seam.size(), 120u) << "it spans the jaw and the reach beside it";
  for (std::size_t i = 1; i < head.seam.size(); ++i) {
    EXPECT_EQ(head.seam[i].x, head.seam[i - 1].x + 1);
  }
  for (const cv::Point& s : head.seam) {
    if (s.x != static_cast<int>(kAxis)) continue;
    EXPECT_GE(s.y, kChin - 1) << "under the chin";
    EXPECT_LE(s.y, kChin + 0.06 * kFaceHeight + 1) << "in a thin band under it";
  }
}

TEST(MovingPart, AutoTakesTheDlibFaceOnTheCharacterAndKeepsTheBodyInB) {
  const Portrait p = drawn_portrait();
  const Image image{p.bgr, cv::Mat()};
  const Matte matte = matte_of(p.alpha);
  const MovingPart part = choose_moving_part(image, matte, {}, {p.face});
  EXPECT_EQ(part.kind, "head");
  EXPECT_EQ(part.detector, PartDetector::dlib);
  EXPECT_EQ(part.reason.rfind("dlib face at 140,120,120,120", 0), 0u) << part.reason;
  ASSERT_TRUE(part.face);
  ASSERT_TRUE(part.axis);
  EXPECT_NEAR(*part.axis, kAxis, 1e-9);
  EXPECT_FALSE(part.seam.empty());
  // Key pose B mirrors the head about the jaw's midline; under the neck it is A.
  const KeyPoses poses = make_mirror_poses(image, matte, part);
  const int below = static_cast<int>(std::ceil(kChin + 0.15 * kFaceHeight));
  cv::Mat diff;
  cv::absdiff(poses.a.bgr.rowRange(below, 400), poses.b.bgr.rowRange(below, 400), diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1) > 12), 0);
  ASSERT_TRUE(poses.face_b);
  EXPECT_NEAR(poses.face_b->landmarks[8].x(), p.face.landmarks[8].x(), 1.0);
}

TEST(MovingPart, AFaceOffTheCharacterDoesNotMove) {
  const Portrait p = drawn_portrait();
  const Image image{p.bgr, cv::Mat()};
  const Matte matte = matte_of(p.alpha);
  Face elsewhere = portrait_face(150, -100);  // on the background, top right
  elsewhere.score = 3;
  EXPECT_EQ(face_on_character({elsewhere}, matte), nullptr);
  const MovingPart alone = choose_moving_part(image, matte, {}, {elsewhere});
  EXPECT_NE(alone.detector, PartDetector::dlib);
  EXPECT_FALSE(alone.face);
  EXPECT_NE(alone.reason.find("the dlib face lies off the character"), std::string::npos)
      << alone.reason;
  // Beside the face on the character, the better-scoring one elsewhere is passed over.
  const MovingPart both = choose_moving_part(image, matte, {}, {elsewhere, p.face});
  EXPECT_EQ(both.detector, PartDetector::dlib);
  ASSERT_TRUE(both.face);
  EXPECT_EQ(both.face->score, 1);
}

TEST(MovingPart, TheFaceAxisIsTheJawsMidline) {
  Face face = portrait_face(0, 0);
  EXPECT_NEAR(face_axis(face), kAxis, 1e-9);
  // Features turned to one side leave the jaw's midline where it is.
  for (int k = 17; k < kFaceLandmarks; ++k) face.landmarks[k].x() += 12;
  EXPECT_NEAR(face_axis(face), kAxis, 1e-9);
  for (int k = 0; k <= 16; ++k) face.landmarks[k].x() += 5;
  EXPECT_NEAR(face_axis(face), kAxis + 5, 1e-9);
}

}  // namespace
}  // namespace charanim
