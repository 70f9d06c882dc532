#include "charanim/correspond/correspondence.hpp"

#include <algorithm>

#include <gtest/gtest.h>
#include <Eigen/QR>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

Matte matte_of(const cv::Mat& mask) {
  Matte m;
  m.alpha = mask.clone();
  m.box = cv::boundingRect(mask);
  m.source = "test";
  return m;
}

// Distance from p to the closed polyline c.
double distance_to_closed(const Contour& c, const Eigen::RowVector2d& p) {
  double best = 1e300;
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    const Eigen::RowVector2d a = c.row(i), b = c.row((i + 1) % c.rows());
    const Eigen::RowVector2d ab = b - a;
    const double t =
        ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

TEST(MovingPart, ParsesEveryForm) {
  EXPECT_EQ(parse_part("auto").mode, PartMode::automatic);
  EXPECT_EQ(parse_part("whole").mode, PartMode::whole);
  const PartOptions r = parse_part("10,20,30,40");
  EXPECT_EQ(r.mode, PartMode::rect);
  EXPECT_EQ(r.rect, cv::Rect(10, 20, 30, 40));
  EXPECT_THROW(parse_part("10,20,0,40"), Error);
  EXPECT_THROW(parse_part("10,20,30"), Error);
  EXPECT_EQ(parse_part("head.png").mode, PartMode::mask);
}

TEST(MovingPart, AutoWithoutAFaceIsTheWholeCharacter) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const MovingPart part = choose_moving_part(Image{c.bgr, cv::Mat()}, matte_of(c.mask), {});
  EXPECT_EQ(part.kind, "whole");
  EXPECT_FALSE(part.reason.empty());
}

TEST(MirrorPoses, WholePartIsAPlainMirror) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte m = matte_of(c.mask);
  PartOptions whole;
  whole.mode = PartMode::whole;
  const KeyPoses poses = make_mirror_poses(Image{c.bgr, cv::Mat()}, m,
                                           choose_moving_part(Image{c.bgr, cv::Mat()}, m, whole));
  // Mirrored about its axis of symmetry: inside the returned box, which covers the character.
  const cv::Rect box = poses.part.box;
  EXPECT_EQ(box & m.box, m.box);
  cv::Mat flipped;
  cv::flip(c.mask(box), flipped, 1);
  EXPECT_EQ(cv::norm(poses.b.alpha(box), flipped, cv::NORM_INF), 0);
  EXPECT_EQ(poses.b.bgr.at<cv::Vec3b>(0, 0), c.bgr.at<cv::Vec3b>(0, 0)) << "outside unchanged";
  EXPECT_EQ(mirror_x(m.box.x, m.box), m.box.x + m.box.width - 1);
}

TEST(MirrorPoses, MirrorAxisIsTheShapesOwnAxisOfSymmetry) {
  // A symmetric figure (a disc with two eyes) with a one-sided lump that widens its box: the
  // box's centre line is off the figure's axis; the mirror axis found is the figure's (x = 100).
  cv::Mat bgr(200, 260, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::Mat alpha = cv::Mat::zeros(bgr.size(), CV_8UC1);
  cv::circle(bgr, {100, 100}, 60, cv::Scalar(180, 190, 200), cv::FILLED);
  cv::circle(alpha, {100, 100}, 60, 255, cv::FILLED);
  cv::circle(bgr, {80, 90}, 8, cv::Scalar(20, 20, 20), cv::FILLED);
  cv::circle(bgr, {120, 90}, 8, cv::Scalar(20, 20, 20), cv::FILLED);
  cv::rectangle(bgr, cv::Rect(160, 95, 30, 10), cv::Scalar(180, 190, 200), cv::FILLED);
  cv::rectangle(alpha, cv::Rect(160, 95, 30, 10), 255, cv::FILLED);
  const cv::Rect box = cv::boundingRect(alpha);  // x 40 … 189: centre 114.5
  const cv::Rect mirror = symmetric_mirror_box(bgr, alpha, box);
  EXPECT_NEAR(mirror.x + (mirror.width - 1) / 2.0, 100, 1.0);
  EXPECT_EQ(mirror.y, box.y);
  EXPECT_EQ(mirror.height, box.height);
  EXPECT_EQ(mirror & box, box) << "covers the part";
}

TEST(MirrorPoses, RectPartLeavesTheRestUnchanged) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte m = matte_of(c.mask);
  PartOptions top;
  top.mode = PartMode::rect;
  top.rect = cv::Rect(m.box.x, m.box.y, m.box.width, m.box.height / 2);
  const MovingPart part = choose_moving_part(Image{c.bgr, cv::Mat()}, m, top);
  const KeyPoses poses = make_mirror_poses(Image{c.bgr, cv::Mat()}, m, part);
  const cv::Rect bottom(m.box.x, m.box.y + m.box.height * 3 / 4, m.box.width, m.box.height / 4);
  EXPECT_EQ(cv::norm(poses.b.alpha(bottom), c.mask(bottom), cv::NORM_INF), 0);
}

TEST(MirrorPoses, APartMirrorLeavesNoHoleWhereThePartWas) {
  // A lopsided head: a disc with a bump on its right. Mirrored, the bump goes to the left and the
  // right side is no longer covered by the part; B keeps A's own pixels there, no hole.
  const cv::Size size(200, 200);
  cv::Mat bgr(size, CV_8UC3, cv::Scalar(40, 120, 200)), mask = cv::Mat::zeros(size, CV_8UC1);
  cv::randu(bgr, 0, 255);
  cv::circle(mask, {100, 70}, 40, 255, cv::FILLED);
  cv::circle(mask, {140, 60}, 15, 255, cv::FILLED);      // the bump (hair on one side)
  cv::rectangle(mask, {70, 105}, {130, 190}, 255, cv::FILLED);  // the body
  const Matte m = matte_of(mask);
  PartOptions top;
  top.mode = PartMode::rect;
  top.rect = cv::Rect(50, 20, 110, 80);
  const MovingPart part = choose_moving_part(Image{bgr, cv::Mat()}, m, top);
  const KeyPoses poses = make_mirror_poses(Image{bgr, cv::Mat()}, m, part);
  cv::Mat less;
  cv::compare(poses.b.alpha, m.alpha, less, cv::CMP_LT);
  EXPECT_EQ(cv::countNonZero(less), 0) << "B covers at least what A covers";
  // The bump's far side (x 150–154), outside the mirrored part: A's pixels as they are.
  const int axis2 = 2 * poses.part.box.x + poses.part.box.width - 1;  // 2·axis
  ASSERT_EQ(m.alpha.at<std::uint8_t>(60, axis2 - 152), 0) << "nothing mirrors onto x = 152";
  EXPECT_EQ(poses.b.alpha.at<std::uint8_t>(60, 152), 255);
  EXPECT_EQ(poses.b.bgr.at<cv::Vec3b>(60, 152), bgr.at<cv::Vec3b>(60, 152));
}

TEST(Correspond, MirrorAnchorsDoNotCrossAndTheRingStaysStill) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  const Matte m = matte_of(c.mask);
  const Image image{c.bgr, cv::Mat()};
  const KeyPoses poses = make_mirror_poses(image, m, choose_moving_part(image, m, {}));
  const Correspondence corr = correspond(poses, cv::Mat(), cv::Mat());
  ASSERT_GT(corr.anchors.size(), 64);
  ASSERT_EQ(static_cast<Eigen::Index>(corr.source.size()), corr.anchors.size());
  EXPECT_EQ(count_crossing_paths(corr.anchors), 0);
  int silhouette = 0;
  for (Eigen::Index i = 0; i < corr.anchors.size(); ++i) {
    if (corr.source[static_cast<std::size_t>(i)] == AnchorSource::ring) {
      EXPECT_TRUE(corr.anchors.from.row(i).isApprox(corr.anchors.to.row(i)));
    }
    if (corr.source[static_cast<std::size_t>(i)] == AnchorSource::silhouette) {
      ++silhouette;
      // Every silhouette target lies on B's silhouette.
      const Eigen::RowVector2d b = corr.anchors.to.row(i);
      EXPECT_LT(distance_to_closed(corr.contours_b[0], b), 1e-6);
    }
  }
  EXPECT_GT(silhouette, 32);
}

// A drawn figure with no face for the cascades: a round head on a narrow neck over a wide body.
cv::Mat figure_with_a_neck(int neck_width) {
  cv::Mat mask(320, 240, CV_8UC1, cv::Scalar(0));
  cv::circle(mask, {120, 70}, 40, 255, cv::FILLED);
  cv::rectangle(mask, cv::Rect(120 - neck_width / 2, 100, neck_width, 40), 255, cv::FILLED);
  cv::rectangle(mask, cv::Rect(70, 140, 100, 150), 255, cv::FILLED);
  return mask;
}

TEST(MovingPart, AutoFindsADrawnHeadAboveItsNeck) {
  const cv::Mat mask = figure_with_a_neck(16);
  cv::Mat bgr(mask.size(), CV_8UC3, cv::Scalar(230, 200, 150));
  bgr.setTo(cv::Scalar(60, 90, 200), mask);
  const MovingPart part = choose_moving_part(Image{bgr, cv::Mat()}, matte_of(mask), {});
  EXPECT_EQ(part.kind, "head") << part.reason;
  EXPECT_FALSE(part.face);
  EXPECT_NEAR(part.box.y, 30, 2);
  EXPECT_NEAR(part.box.x, 80, 2);
  EXPECT_NEAR(part.box.width, 81, 3);
  EXPECT_LE(part.box.br().y, 141) << "the head ends at the neck, above the shoulders";
  EXPECT_EQ(part.mask.at<std::uint8_t>(250, 120), 0) << "the body is not in the part";
  // A neck as wide as half the head is no neck: the whole character; and neck_ratio 0 never looks.
  EXPECT_EQ(choose_moving_part(Image{bgr, cv::Mat()}, matte_of(figure_with_a_neck(44)), {}).kind,
            "whole");
  PartOptions never;
  never.neck_ratio = 0;
  EXPECT_EQ(choose_moving_part(Image{bgr, cv::Mat()}, matte_of(mask), never).kind, "whole");
}

TEST(Correspond, MirroredHeadsFeaturesSlideAcrossItAsOneLayout) {
  // A round drawn head turned to the picture's right: both eyes and the mouth right of its axis
  // (x = 100). Its mirror has them left of it; the turn carries the layout as a whole, each eye
  // to the mirror of the other (x 110 → 59, 140 → 89), not to its own twin across the axis.
  cv::Mat mask(200, 200, CV_8UC1, cv::Scalar(0));
  cv::circle(mask, {100, 100}, 60, 255, cv::FILLED);
  cv::Mat bgr(mask.size(), CV_8UC3, cv::Scalar(230, 190, 140));
  bgr.setTo(cv::Scalar(150, 190, 240), mask);
  for (const int x : {110, 140}) {
    cv::circle(bgr, {x, 90}, 9, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::circle(bgr, {x + 2, 91}, 5, cv::Scalar(40, 30, 30), cv::FILLED);
  }
  cv::ellipse(bgr, {125, 128}, {16, 7}, 0, 0, 180, cv::Scalar(40, 30, 120), 3);
  KeyPoses poses;
  poses.kind = KeyPoseKind::mirror;
  poses.a = {bgr.clone(), mask.clone()};
  poses.part.kind = "head";
  poses.part.mask = mask.clone();
  poses.part.box = cv::Rect(40, 40, 121, 121);
  poses.b = {bgr.clone(), mask.clone()};
  cv::flip(bgr(poses.part.box), poses.b.bgr(poses.part.box), 1);  // x ↦ 200 − x
  cv::flip(mask(poses.part.box), poses.b.alpha(poses.part.box), 1);

  auto eye_moves = [&](const CorrespondOptions& o) {
    const Correspondence corr = correspond(poses, cv::Mat(), cv::Mat(), o);
    EXPECT_EQ(count_crossing_paths(corr.anchors), 0);
    std::vector<double> dx;
    for (Eigen::Index i = 0; i < corr.anchors.size(); ++i) {
      const Eigen::Vector2d a = corr.anchors.from.row(i).transpose();
      if (corr.source[static_cast<std::size_t>(i)] != AnchorSource::flow) continue;
      if ((a - Eigen::Vector2d(110, 90)).norm() > 12 && (a - Eigen::Vector2d(140, 90)).norm() > 12)
        continue;
      dx.push_back(corr.anchors.to(i, 0) - a.x());
    }
    return dx;
  };
  std::vector<double> with = eye_moves({});
  ASSERT_GE(with.size(), 3u);
  std::nth_element(with.begin(), with.begin() + with.size() / 2, with.end());
  EXPECT_NEAR(with[with.size() / 2], -51, 4) << "median move of the flow anchors on the eyes";
  CorrespondOptions off;
  off.mirror_interior_shift = false;
  std::vector<double> without = eye_moves(off);
  ASSERT_GE(without.size(), 3u);
  std::nth_element(without.begin(), without.begin() + without.size() / 2, without.end());
  EXPECT_GT(std::abs(without[without.size() / 2] + 51), 8)
      << "without the interior pre-alignment the eyes do not travel as one layout";
}

TEST(Correspond, TwoPicturesOfATranslatedCharacterGiveTheTranslation) {
  test::SyntheticCharacter c = test::make_synthetic_character({260, 220});
  // Texture on the character, so that the dense registration has something to hold on to.
  cv::Mat texture(c.bgr.size(), CV_8UC3);
  cv::randu(texture, 0, 60);
  cv::GaussianBlur(texture, texture, cv::Size(5, 5), 0);
  cv::add(c.bgr, texture, c.bgr, c.mask);
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 6, 0, 1, 4);
  cv::Mat bgr_b, mask_b;
  cv::warpAffine(c.bgr, bgr_b, shift, c.bgr.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  cv::warpAffine(c.mask, mask_b, shift, c.mask.size(), cv::INTER_NEAREST);
  // Same background in both pictures: paste B's character over A's background.
  cv::Mat b = c.bgr.clone();
  bgr_b.copyTo(b, mask_b);
  const KeyPoses poses = make_two_picture_poses(Image{c.bgr, cv::Mat()}, matte_of(c.mask),
                                                Image{b, cv::Mat()}, matte_of(mask_b));
  const Correspondence corr = correspond(poses, cv::Mat(), cv::Mat());
  std::vector<double> errors;
  for (Eigen::Index i = 0; i < corr.anchors.size(); ++i) {
    const AnchorSource s = corr.source[static_cast<std::size_t>(i)];
    if (s != AnchorSource::silhouette && s != AnchorSource::flow) continue;
    errors.push_back(
        (corr.anchors.to.row(i) - corr.anchors.from.row(i) - Eigen::RowVector2d(6, 4)).norm());
  }
  ASSERT_GT(errors.size(), 50u);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], 1.0);
}

TEST(Correspond, SecondPoseOfAnotherSizeIsAnInputError) {
  const test::SyntheticCharacter a = test::make_synthetic_character({100, 80});
  const test::SyntheticCharacter b = test::make_synthetic_character({90, 80});
  EXPECT_THROW(make_two_picture_poses(Image{a.bgr, {}}, matte_of(a.mask), Image{b.bgr, {}},
                                      matte_of(b.mask)),
               Error);
}

}  // namespace
}  // namespace charanim
