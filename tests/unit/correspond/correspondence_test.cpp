#include "charanim/correspond/correspondence.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/QR>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

using test::matte_of;

// A textured synthetic character (the dense registration needs texture to hold on to) and a
// second picture of it moved by (+6, +4) over the first picture's background, as two poses.
struct ShiftedPair {
  test::SyntheticCharacter a;
  KeyPoses poses;
};

ShiftedPair shifted_textured_pair() {
  ShiftedPair pair{test::make_synthetic_character({260, 220}), {}};
  test::SyntheticCharacter& c = pair.a;
  cv::Mat texture(c.bgr.size(), CV_8UC3);
  cv::randu(texture, 0, 60);
  cv::GaussianBlur(texture, texture, cv::Size(5, 5), 0);
  cv::add(c.bgr, texture, c.bgr, c.mask);
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 6, 0, 1, 4);
  cv::Mat bgr_b, mask_b;
  cv::warpAffine(c.bgr, bgr_b, shift, c.bgr.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  cv::warpAffine(c.mask, mask_b, shift, c.mask.size(), cv::INTER_NEAREST);
  cv::Mat b = c.bgr.clone();
  bgr_b.copyTo(b, mask_b);
  pair.poses = make_two_picture_poses(Image{c.bgr, cv::Mat()}, matte_of(c.mask),
                                      Image{b, cv::Mat()}, matte_of(mask_b));
  return pair;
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
  const ShiftedPair pair = shifted_textured_pair();
  const test::SyntheticCharacter& c = pair.a;
  const KeyPoses& poses = pair.poses;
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

// A frontal face in the 68-point layout, its midline at axis_x and its features (brows, nose,
// eyes, lips) moved sideways by `shift` (a face turned that way, its jaw line unchanged).
FaceLandmarks face_template(double axis_x, double y0, double shift) {
  const auto on_ellipse = [](double cx, double cy, double rx, double ry, double degrees) {
    const double t = degrees * std::numbers::pi / 180.0;
    return Eigen::Vector2d(cx + rx * std::cos(t), cy - ry * std::sin(t));
  };
  FaceLandmarks p;
  for (int k = 0; k <= 16; ++k) p[k] = on_ellipse(axis_x, y0, 70, 90, 180.0 + 180.0 * k / 16.0);
  const double x = axis_x + shift;
  for (int k = 0; k < 5; ++k) {
    p[17 + k] = Eigen::Vector2d(x - 55 + 10 * k, y0 - 45 - 2 * k);
    p[22 + k] = Eigen::Vector2d(x + 15 + 10 * k, y0 - 53 + 2 * k);
  }
  for (int k = 0; k < 4; ++k) p[27 + k] = Eigen::Vector2d(x, y0 - 25 + 12 * k);
  for (int k = 0; k < 5; ++k) p[31 + k] = Eigen::Vector2d(x - 12 + 6 * k, y0 + 28);
  const double eye_angles[6] = {180, 120, 60, 0, -60, -120};
  for (int k = 0; k < 6; ++k) {
    p[36 + k] = on_ellipse(x - 30, y0 - 25, 14, 7, eye_angles[k]);
    p[42 + k] = on_ellipse(x + 30, y0 - 25, 14, 7, eye_angles[k]);
  }
  for (int k = 0; k < 12; ++k) p[48 + k] = on_ellipse(x, y0 + 50, 25, 10, 180 - 30 * k);
  for (int k = 0; k < 8; ++k) p[60 + k] = on_ellipse(x, y0 + 50, 18, 4, 180 - 45 * k);
  return p;
}

cv::Point pixel(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))};
}

// A portrait: a head (skin, hair above) on a neck and shoulders, its face drawn where the
// landmarks say (brows, eyes with pupils, a nose, lips), over a plain background.
struct Portrait {
  cv::Mat bgr, mask, head;
  Face face;
};

Portrait draw_portrait(const FaceLandmarks& landmarks, cv::Size size) {
  Portrait p;
  p.bgr = cv::Mat(size, CV_8UC3, cv::Scalar(200, 170, 120));
  p.mask = cv::Mat::zeros(size, CV_8UC1);
  p.head = cv::Mat::zeros(size, CV_8UC1);
  const Eigen::Vector2d c = (landmarks[0] + landmarks[16]) / 2;
  cv::ellipse(p.head, pixel(c), {82, 112}, 0, 0, 360, 255, cv::FILLED);
  cv::rectangle(p.mask, cv::Rect(pixel(c).x - 30, pixel(c).y + 90, 60, 50), 255, cv::FILLED);
  cv::rectangle(p.mask, cv::Rect(pixel(c).x - 110, pixel(c).y + 135, 220, size.height), 255,
                cv::FILLED);
  p.bgr.setTo(cv::Scalar(90, 110, 150), p.mask);  // clothes
  p.mask |= p.head;
  p.bgr.setTo(cv::Scalar(150, 180, 225), p.head);  // skin
  cv::ellipse(p.bgr, pixel(c) - cv::Point(0, 75), {80, 40}, 0, 180, 360, cv::Scalar(40, 50, 70),
              cv::FILLED);  // hair
  const auto poly = [&](int first, int last, bool closed, const cv::Scalar& colour, int t) {
    std::vector<cv::Point> pts;
    for (int k = first; k <= last; ++k) pts.push_back(pixel(landmarks[k]));
    cv::polylines(p.bgr, pts, closed, colour, t, cv::LINE_AA);
  };
  poly(17, 21, false, cv::Scalar(40, 50, 70), 3);
  poly(22, 26, false, cv::Scalar(40, 50, 70), 3);
  for (const int first : {36, 42}) {
    std::vector<cv::Point> eye;
    for (int k = first; k < first + 6; ++k) eye.push_back(pixel(landmarks[k]));
    cv::fillConvexPoly(p.bgr, eye, cv::Scalar(245, 245, 245), cv::LINE_AA);
    cv::circle(p.bgr, pixel((landmarks[first + 1] + landmarks[first + 4]) / 2), 4,
               cv::Scalar(60, 40, 30), cv::FILLED, cv::LINE_AA);
  }
  poly(27, 30, false, cv::Scalar(110, 130, 180), 2);
  poly(31, 35, false, cv::Scalar(90, 100, 150), 2);
  poly(48, 59, true, cv::Scalar(70, 70, 170), 3);
  p.face.landmarks = landmarks;
  p.face.box = cv::Rect2d(c.x() - 70, c.y() - 70, 141, 141);
  p.face.score = 1;
  p.face.yaw_estimate = estimate_yaw(landmarks);
  return p;
}

// The mirror poses of a portrait whose head is the part, found as dlib would, about the jaw's
// midline.
KeyPoses portrait_mirror_poses(const Portrait& p) {
  MovingPart part;
  part.mask = p.head.clone();
  part.box = cv::boundingRect(p.head);
  part.kind = "head";
  part.detector = PartDetector::dlib;
  part.face = p.face;
  part.axis = (p.face.landmarks[0].x() + p.face.landmarks[16].x()) / 2;
  return make_mirror_poses(Image{p.bgr, cv::Mat()}, matte_of(p.mask), part);
}

// The anchors of `corr` from one source.
Anchors anchors_from(const Correspondence& corr, AnchorSource source) {
  std::vector<Eigen::Index> rows;
  for (Eigen::Index i = 0; i < corr.anchors.size(); ++i)
    if (corr.source[static_cast<std::size_t>(i)] == source) rows.push_back(i);
  Anchors out;
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  out.from.resize(n, 2);
  out.to.resize(n, 2);
  out.weight.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    out.from.row(k) = corr.anchors.from.row(rows[static_cast<std::size_t>(k)]);
    out.to.row(k) = corr.anchors.to.row(rows[static_cast<std::size_t>(k)]);
    out.weight(k) = corr.anchors.weight(rows[static_cast<std::size_t>(k)]);
  }
  return out;
}

// Expects the landmark anchors of `corr` to be exactly landmark k of A → landmark k of B, all 68.
void expect_landmark_pairs(const Correspondence& corr, const Face& a, const Face& b) {
  const Anchors lm = anchors_from(corr, AnchorSource::landmark);
  ASSERT_EQ(lm.size(), kFaceLandmarks);
  for (int k = 0; k < kFaceLandmarks; ++k) {
    EXPECT_LT((lm.from.row(k).transpose() - a.landmarks[k]).norm(), 1e-9) << "landmark " << k;
    EXPECT_LT((lm.to.row(k).transpose() - b.landmarks[k]).norm(), 1e-9) << "landmark " << k;
  }
  EXPECT_GT(lm.weight.minCoeff(), CorrespondOptions{}.block_weight) << "stronger than blocks";
}

TEST(Correspond, LandmarkAnchorsOfATurnedFaceKeepOrientation) {
  // A face turned to the picture's right (its features 24 px right of the jaw's midline at
  // x = 160); in its mirror they are 24 px left of it, each landmark where its mirror label's
  // reflection is: the layout slides 48 px left as a whole.
  const Portrait p = draw_portrait(face_template(160, 170, 24), {320, 360});
  const KeyPoses poses = portrait_mirror_poses(p);
  ASSERT_TRUE(poses.face_a && poses.face_b);
  EXPECT_NEAR(poses.part.box.x + (poses.part.box.width - 1) / 2.0, 160, 0.5) << "the jaw's axis";
  const Correspondence corr = correspond(poses, cv::Mat(), cv::Mat());
  EXPECT_STREQ(to_string(AnchorSource::landmark), "landmark");
  expect_landmark_pairs(corr, *poses.face_a, *poses.face_b);
  EXPECT_EQ(count_crossing_paths(anchors_from(corr, AnchorSource::landmark)), 0);
  EXPECT_EQ(count_crossing_paths(corr.anchors), 0);
  // The features slide as one layout: the nose tip (30) and the eyes' centres move 48 px left.
  for (const int k : {30, 37, 44})
    EXPECT_NEAR(poses.face_b->landmarks[k].x() - poses.face_a->landmarks[k].x(), -48, 1e-9);
  // The flow on the eyes follows the landmarks, not each eye's own mirrored twin.
  std::vector<double> dx;
  for (Eigen::Index i = 0; i < corr.anchors.size(); ++i) {
    if (corr.source[static_cast<std::size_t>(i)] != AnchorSource::flow) continue;
    const Eigen::Vector2d a = corr.anchors.from.row(i).transpose();
    for (const int eye : {36, 42})
      if ((a - (p.face.landmarks[eye] + p.face.landmarks[eye + 3]) / 2).norm() < 12)
        dx.push_back(corr.anchors.to(i, 0) - a.x());
  }
  ASSERT_GE(dx.size(), 3u);
  for (const double d : dx) EXPECT_NEAR(d, -48, 0.2 * 60) << "within the landmark agreement";
}

TEST(Correspond, LandmarkAnchorsSurviveTheAnchorsThatCrossThem) {
  // Two pictures of a textured character moved (+6, +4), but a face whose landmarks claim a move
  // of (−30, +24): the flow and silhouette anchors follow the picture and cross the landmarks.
  // paths. The weaker anchors are dropped, the 68 landmark anchors all stay.
  ShiftedPair pair = shifted_textured_pair();
  const test::SyntheticCharacter& c = pair.a;
  KeyPoses& poses = pair.poses;
  const cv::Rect box = cv::boundingRect(c.mask);
  Face fa;
  fa.landmarks = face_template(box.x + box.width / 2.0, box.y + box.height / 2.0, 0);
  for (Eigen::Vector2d& q : fa.landmarks) q = (q - fa.landmarks[30]) * 0.3 + fa.landmarks[30];
  Face fb = fa;
  for (Eigen::Vector2d& q : fb.landmarks) q += Eigen::Vector2d(-30, 24);
  poses.face_a = fa;
  poses.face_b = fb;
  const Correspondence corr = correspond(poses, cv::Mat(), cv::Mat());
  EXPECT_GT(corr.removed_crossing, 0);
  EXPECT_EQ(count_crossing_paths(corr.anchors), 0);
  expect_landmark_pairs(corr, fa, fb);
  // A landmark outside the picture (in either pose) is no anchor; the others stay.
  poses.face_a->landmarks[0] = Eigen::Vector2d(-3, 40);
  poses.face_b->landmarks[16] = Eigen::Vector2d(40, poses.a.bgr.rows + 2.0);
  const Anchors lm = anchors_from(correspond(poses, cv::Mat(), cv::Mat()), AnchorSource::landmark);
  EXPECT_EQ(lm.size(), kFaceLandmarks - 2);
}

TEST(Correspond, TwoPicturesPairLandmarksByLabelAndCheckTheFlowAgainstThem) {
  // Two portraits, the second moved 10 px right: landmark k pairs with landmark k (not with the
  // nearest point of the other face), and the flow inside the face, which agrees with them, stays.
  const Portrait a = draw_portrait(face_template(150, 170, 6), {320, 360});
  const Portrait b = draw_portrait(face_template(160, 170, 6), {320, 360});
  KeyPoses poses = make_two_picture_poses(Image{a.bgr, cv::Mat()}, matte_of(a.mask),
                                          Image{b.bgr, cv::Mat()}, matte_of(b.mask));
  poses.face_a = a.face;
  poses.face_b = b.face;
  const Correspondence corr = correspond(poses, cv::Mat(), cv::Mat());
  expect_landmark_pairs(corr, a.face, b.face);
  int in_face = 0;
  for (Eigen::Index i = 0; i < corr.anchors.size(); ++i) {
    if (corr.source[static_cast<std::size_t>(i)] != AnchorSource::flow) continue;
    const Eigen::Vector2d from = corr.anchors.from.row(i).transpose();
    if ((from - a.face.landmarks[30]).norm() > 40) continue;
    ++in_face;
    EXPECT_NEAR(corr.anchors.to(i, 0) - from.x(), 10, 0.2 * 60);
  }
  EXPECT_GT(in_face, 5);
  // A second face read 25 px off to the right (more than the agreement allows): the flow inside
  // the face disagrees with its landmarks and is left out there.
  Face off = b.face;
  for (Eigen::Vector2d& q : off.landmarks) q += Eigen::Vector2d(25, 0);
  poses.face_b = off;
  const Correspondence checked = correspond(poses, cv::Mat(), cv::Mat());
  for (Eigen::Index i = 0; i < checked.anchors.size(); ++i) {
    if (checked.source[static_cast<std::size_t>(i)] != AnchorSource::flow) continue;
    EXPECT_GT((checked.anchors.from.row(i).transpose() - a.face.landmarks[30]).norm(), 40)
        << "a flow anchor inside the face that disagrees with the landmarks";
  }
}

}  // namespace
}  // namespace charanim
