#include "charanim/correspond/keypose.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "support/test_support.hpp"

namespace charanim {
namespace {

using test::matte_of;

// A lopsided head on a neck and shoulders: a disc with a bun on the picture's right, a neck
// below it, a wide body below that. Random colours, so that every pixel is traceable.
struct Portrait {
  cv::Mat bgr, alpha;
  cv::Mat head;  // the hard head region: disc and bun, above the neck
};

Portrait make_portrait() {
  const cv::Size size(240, 260);
  Portrait p;
  p.bgr.create(size, CV_8UC3);
  cv::randu(p.bgr, 0, 255);
  p.alpha = cv::Mat::zeros(size, CV_8UC1);
  cv::circle(p.alpha, {120, 80}, 45, 255, cv::FILLED);
  cv::circle(p.alpha, {168, 60}, 18, 255, cv::FILLED);             // the bun
  cv::rectangle(p.alpha, cv::Rect(105, 120, 30, 40), 255, cv::FILLED);  // the neck
  cv::rectangle(p.alpha, cv::Rect(40, 160, 160, 100), 255, cv::FILLED);  // the body
  p.head = cv::Mat::zeros(size, CV_8UC1);
  p.head(cv::Rect(0, 0, size.width, 125)).setTo(255, p.alpha(cv::Rect(0, 0, size.width, 125)));
  return p;
}

// The head's soft mask: 255 on the head, falling to 0 over a few pixels outside it.
cv::Mat soft_mask(const cv::Mat& hard) {
  cv::Mat grown, soft;
  cv::dilate(hard, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  cv::GaussianBlur(grown, soft, {13, 13}, 0);
  return cv::max(soft, hard);
}

KeyPoses head_poses(const Portrait& p, double axis) {
  MovingPart part;
  part.kind = "head";
  part.mask = soft_mask(p.head);
  part.box = cv::boundingRect(p.head);
  part.axis = axis;
  return make_mirror_poses(Image{p.bgr, cv::Mat()}, matte_of(p.alpha), part);
}

TEST(MirrorPoses, AMirroredHeadReplacesTheHeadInsteadOfCoveringIt) {
  const Portrait p = make_portrait();
  const KeyPoses poses = head_poses(p, 120.0);
  EXPECT_EQ(poses.part.box.x + (poses.part.box.width - 1) / 2.0, 120.0) << "about the given axis";
  // The bun's place (x = 175 mirrors to 65, outside the disc): no longer covered in B.
  ASSERT_EQ(p.alpha.at<std::uint8_t>(60, 65), 0);
  EXPECT_EQ(poses.b.alpha.at<std::uint8_t>(60, 175), 0) << "the plate shows, not the bun twice";
  // The mirrored bun, on the other side, is A's bun.
  EXPECT_EQ(poses.b.alpha.at<std::uint8_t>(60, 65), 255);
  EXPECT_EQ(poses.b.bgr.at<cv::Vec3b>(60, 65), p.bgr.at<cv::Vec3b>(60, 175));
  // The body under the neck is A's, pixel for pixel.
  const cv::Rect body(40, 170, 160, 90);
  EXPECT_EQ(cv::norm(poses.b.alpha(body), p.alpha(body), cv::NORM_INF), 0);
  cv::Mat diff;
  cv::absdiff(poses.b.bgr(body), p.bgr(body), diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
  // Across the seam in the neck the mirror and A blend at full coverage: no hole, no dip.
  for (int y = 118; y < 135; ++y)
    for (int x = 108; x < 132; ++x)
      EXPECT_GE(poses.b.alpha.at<std::uint8_t>(y, x), 254) << x << "," << y;
}

TEST(MirrorPoses, AFaceOnThePartIsMirroredWithItsLabels) {
  const Portrait p = make_portrait();
  Face face;
  face.box = cv::Rect2d(90, 50, 60, 60);
  for (int k = 0; k < kFaceLandmarks; ++k) face.landmarks[k] = {95.0 + (k % 10) * 4, 55.0 + k / 2};
  MovingPart part;
  part.kind = "head";
  part.mask = soft_mask(p.head);
  part.box = cv::boundingRect(p.head);
  part.axis = 118.0;
  part.face = face;
  const KeyPoses poses = make_mirror_poses(Image{p.bgr, cv::Mat()}, matte_of(p.alpha), part);
  ASSERT_TRUE(poses.face_a && poses.face_b);
  for (int k = 0; k < kFaceLandmarks; ++k) {
    const Eigen::Vector2d& a = poses.face_a->landmarks[mirror_label(k)];
    EXPECT_DOUBLE_EQ(poses.face_b->landmarks[k].x(), 2 * 118.0 - a.x());
    EXPECT_DOUBLE_EQ(poses.face_b->landmarks[k].y(), a.y());
  }
}

}  // namespace
}  // namespace charanim
