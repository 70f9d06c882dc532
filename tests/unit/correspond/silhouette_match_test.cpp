#include "charanim/correspond/silhouette_match.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "support/test_support.hpp"

namespace charanim {
namespace {

TEST(CyclicShift, RecoversAKnownShift) {
  Contour a(50, 2);
  for (int i = 0; i < 50; ++i) a.row(i) << std::cos(i * 0.1257) * 10 + i * 0.01, std::sin(i * 0.1257) * 7;
  Contour b(50, 2);
  for (int i = 0; i < 50; ++i) b.row((i + 13) % 50) = a.row(i);
  EXPECT_EQ(best_cyclic_shift(a, b), 13);
}

TEST(MirrorPoses, MirrorInsideThePartOnly) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  Matte m;
  m.alpha = c.mask;
  m.box = cv::boundingRect(c.mask);
  const KeyPoses poses = make_mirror_poses(Image{c.bgr, cv::Mat()}, m, m.box);
  cv::Mat flipped;
  cv::flip(c.mask(m.box), flipped, 1);
  EXPECT_EQ(cv::norm(poses.b.alpha(m.box), flipped, cv::NORM_INF), 0);
  EXPECT_EQ(poses.b.bgr.at<cv::Vec3b>(0, 0), c.bgr.at<cv::Vec3b>(0, 0)) << "outside unchanged";
  EXPECT_EQ(mirror_x(m.box.x, m.box), m.box.x + m.box.width - 1);
}

TEST(MatchSilhouettes, KeepsDirectionOfTravelAndRingIsStill) {
  const test::SyntheticCharacter c = test::make_synthetic_character();
  Matte m;
  m.alpha = c.mask;
  m.box = cv::boundingRect(c.mask);
  const KeyPoses poses = make_mirror_poses(Image{c.bgr, cv::Mat()}, m, m.box);
  const Anchors anchors = match_silhouettes(poses);
  ASSERT_GT(anchors.size(), 64);
  // Every silhouette target lies on B's silhouette; consecutive targets stay close (no
  // reversal of the direction of travel, which would jump across the shape).
  int silhouette = 0;
  for (Eigen::Index i = 0; i < anchors.size(); ++i) {
    if (anchors.weight(i) != 1.0) {
      EXPECT_TRUE(anchors.from.row(i).isApprox(anchors.to.row(i))) << "ring anchors are identity";
      continue;
    }
    ++silhouette;
  }
  ASSERT_GT(silhouette, 10);
  double largest_step = 0;
  for (int i = 0; i + 1 < silhouette; ++i) largest_step = std::max(largest_step, (anchors.to.row(i + 1) - anchors.to.row(i)).norm());
  EXPECT_LT(largest_step, 10.0);
}

}  // namespace
}  // namespace charanim
