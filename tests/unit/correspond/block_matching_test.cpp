#include "charanim/correspond/block_matching.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "charanim/contour/contour.hpp"
#include "charanim/correspond/feature_blocks.hpp"

namespace charanim {
namespace {

Contour prepared(const Contour& traced, double spacing) {
  Contour c = smooth_closed(traced, 1);
  if (signed_area2(c) < 0) c = c.colwise().reverse().eval();
  return resample_closed(c, static_cast<int>(std::lround(perimeter(c) / spacing)));
}

// Every outer contour of `mask`, prepared.
std::vector<Contour> contours_of(const cv::Mat& mask, double spacing) {
  std::vector<std::vector<cv::Point>> found;
  cv::findContours(mask.clone(), found, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::vector<Contour> out;
  for (const auto& f : found) {
    if (f.size() < 20) continue;
    Contour c(static_cast<Eigen::Index>(f.size()), 2);
    for (std::size_t i = 0; i < f.size(); ++i) c.row(static_cast<Eigen::Index>(i)) << f[i].x, f[i].y;
    out.push_back(prepared(c, spacing));
  }
  // findContours' order is raster order of the contours' starting points: fine for the tests.
  return out;
}

TEST(BlockMatching, SegmentsCross) {
  using V = Eigen::Vector2d;
  EXPECT_TRUE(segments_cross(V(0, 0), V(10, 10), V(0, 10), V(10, 0)));
  EXPECT_FALSE(segments_cross(V(0, 0), V(10, 0), V(0, 1), V(10, 1)));      // parallel
  EXPECT_FALSE(segments_cross(V(0, 0), V(4, 4), V(0, 10), V(10, 0)));      // stops short
  EXPECT_FALSE(segments_cross(V(0, 0), V(10, 0), V(5, 0), V(15, 0)));      // collinear overlap
  EXPECT_FALSE(segments_cross(V(0, 0), V(10, 10), V(10, 10), V(20, 0)));   // shared end point
  EXPECT_FALSE(segments_cross(V(3, 3), V(3, 3), V(0, 10), V(10, 0)));      // a block that stays
}

// Random unit descriptors, for matching tests that do not need pictures.
Eigen::MatrixXd random_descriptor(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Eigen::MatrixXd d(7, 7);
  for (int i = 0; i < 49; ++i) d(i / 7, i % 7) = g(rng);
  d(0, 0) = 0;
  return d / d.norm();
}

TEST(BlockMatching, ResultDoesNotDependOnTheOrderOfBsCandidates) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 200);
  std::normal_distribution<double> noise(0, 0.05);
  std::vector<FeatureBlock> a(5), b;
  for (int i = 0; i < 5; ++i) {
    a[i].position = {u(rng), u(rng)};
    a[i].moments = random_descriptor(rng);
    FeatureBlock twin = a[i];
    twin.position += Eigen::Vector2d(12, -5);
    twin.moments += Eigen::MatrixXd::NullaryExpr(7, 7, [&] { return noise(rng); });
    twin.moments /= twin.moments.norm();
    b.push_back(twin);
  }
  for (int j = 0; j < 10; ++j) {  // distractors, two of them identical in appearance
    FeatureBlock d;
    d.position = {u(rng), u(rng)};
    d.moments = j == 1 ? b[0].moments : random_descriptor(rng);
    b.push_back(d);
  }
  const BlockMatching reference = match_blocks(a, b);
  ASSERT_EQ(reference.matches.size(), 5u);
  for (const BlockMatch& m : reference.matches) EXPECT_EQ(m.b, m.a) << "each A block finds its twin";

  std::vector<int> perm(b.size());
  for (int trial = 0; trial < 20; ++trial) {
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
    std::vector<FeatureBlock> shuffled;
    for (int p : perm) shuffled.push_back(b[p]);
    const BlockMatching got = match_blocks(a, shuffled);
    ASSERT_EQ(got.matches.size(), reference.matches.size());
    EXPECT_EQ(got.cost, reference.cost);
    for (std::size_t k = 0; k < got.matches.size(); ++k) {
      EXPECT_EQ(got.matches[k].a, reference.matches[k].a);
      EXPECT_EQ(perm[got.matches[k].b], reference.matches[k].b);
      EXPECT_EQ(got.matches[k].mirrored, reference.matches[k].mirrored);
      EXPECT_EQ(got.matches[k].appearance, reference.matches[k].appearance);
    }
  }
}

TEST(BlockMatching, StructureResolvesLookAlikes) {
  // Two A blocks that look the same; B has both, moved together: the layout decides, and the
  // crossing assignment (which swaps them) is never chosen.
  std::mt19937 rng(9);
  const Eigen::MatrixXd same = random_descriptor(rng);
  std::vector<FeatureBlock> a(3), b(3);
  a[0].position = {50, 50};
  a[1].position = {100, 52};
  a[2].position = {75, 100};
  a[0].moments = a[1].moments = same;
  a[2].moments = random_descriptor(rng);
  for (int i = 0; i < 3; ++i) {
    b[i] = a[i];
    b[i].position += Eigen::Vector2d(20, 8);
  }
  std::swap(b[0], b[1]);
  BlockMatchOptions options;
  options.mirror_aware = false;
  const BlockMatching m = match_blocks(a, b, options);
  ASSERT_EQ(m.matches.size(), 3u);
  EXPECT_EQ(m.matches[0].b, 1);
  EXPECT_EQ(m.matches[1].b, 0);
  EXPECT_EQ(m.matches[2].b, 2);
  // Nothing changes but the common move: the cost is the three path terms alone.
  EXPECT_NEAR(m.cost, 3 * 0.5 * std::hypot(20, 8) / std::hypot(70, 58), 1e-12);  // path weight ½
}

TEST(BlockMatching, EmptyInputs) {
  EXPECT_TRUE(match_blocks({}, {}).matches.empty());
  std::vector<FeatureBlock> a(2);
  a[1].position = {10, 0};
  const BlockMatching none = match_blocks(a, {});
  EXPECT_TRUE(none.matches.empty());
  EXPECT_DOUBLE_EQ(none.cost, 2 * 1.0);  // an unmatched block costs 1
  BlockMatchOptions bad;
  bad.part_diagonal = -1;
  EXPECT_TRUE(bad.validate().has_value());
}

// An asymmetric blob with distinct corners, textured inside.
void draw_blob(cv::Mat& grey, cv::Mat& mask) {
  grey = cv::Mat::zeros(260, 260, CV_8UC1);
  mask = cv::Mat::zeros(260, 260, CV_8UC1);
  const std::vector<cv::Point> poly{{70, 60}, {150, 48}, {200, 95}, {185, 170}, {150, 150},
                                    {120, 205}, {60, 180}, {85, 120}};
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, 255);
  cv::ellipse(mask, {150, 110}, {45, 28}, 25, 0, 360, 255, cv::FILLED);
  for (int y = 0; y < grey.rows; ++y)
    for (int x = 0; x < grey.cols; ++x)
      grey.at<uchar>(y, x) = static_cast<uchar>(
          120 + 50 * std::sin(x * 0.21) * std::cos(y * 0.13) + 30 * std::sin((x + 2 * y) * 0.07));
  cv::circle(grey, {110, 100}, 14, 20, cv::FILLED);
  cv::rectangle(grey, {140, 130, 22, 12}, 240, cv::FILLED);
  grey.setTo(0, mask == 0);
}

TEST(BlockMatching, BlocksOfAShapeMovedByASimilarityLandOnTheTruth) {
  cv::Mat grey_a, mask_a;
  draw_blob(grey_a, mask_a);
  const double spacing = 1.0;
  FeatureBlockOptions fa;  // five blocks in A
  const std::vector<FeatureBlock> a =
      select_feature_blocks(contours_of(mask_a, spacing), spacing, grey_a, fa);
  ASSERT_EQ(a.size(), 5u);

  struct Move { double degrees, scale, tx, ty; };
  for (const Move mv : {Move{12, 1.0, 10, -6}, Move{-20, 0.9, -8, 12}, Move{18, 1.1, 6, 9},
                        Move{0, 1.05, 15, 0}}) {
    const cv::Mat rot = cv::getRotationMatrix2D({130, 125}, mv.degrees, mv.scale);
    cv::Mat m = rot.clone();
    m.at<double>(0, 2) += mv.tx;
    m.at<double>(1, 2) += mv.ty;
    cv::Mat grey_b, mask_b;
    cv::warpAffine(grey_a, grey_b, m, grey_a.size(), cv::INTER_LINEAR);
    cv::warpAffine(mask_a, mask_b, m, mask_a.size(), cv::INTER_LINEAR);
    mask_b = mask_b >= 128;
    FeatureBlockOptions fb;
    fb.keep = 15;  // B's candidates outnumber A's
    const std::vector<FeatureBlock> b =
        select_feature_blocks(contours_of(mask_b, spacing), spacing, grey_b, fb);
    ASSERT_GT(b.size(), a.size());

    BlockMatchOptions options;
    options.mirror_aware = false;
    const BlockMatching got = match_blocks(a, b, options);
    EXPECT_GE(got.matches.size(), 5u) << "rotation " << mv.degrees;
    for (const BlockMatch& match : got.matches) {
      const Eigen::Vector2d p = a[match.a].position;
      const Eigen::Vector2d truth(m.at<double>(0, 0) * p.x() + m.at<double>(0, 1) * p.y() + m.at<double>(0, 2),
                                  m.at<double>(1, 0) * p.x() + m.at<double>(1, 1) * p.y() + m.at<double>(1, 2));
      EXPECT_LE((b[match.b].position - truth).norm(), 1.0)
          << "rotation " << mv.degrees << " scale " << mv.scale << " block " << match.a << " at "
          << p.transpose();
    }
  }
}

}  // namespace
}  // namespace charanim

namespace charanim {
namespace {

// A face: an oval with two identical (not mirror-image) teardrop eyes placed symmetrically
// about the picture's vertical centre line, and a notch cut only into its left side. Key pose B
// is its mirror image (the whole picture is the moving part).
struct Face {
  cv::Mat grey, silhouette, eyes;
  std::vector<Eigen::Vector2d> eye_centres;
  Eigen::Vector2d notch;  // the notch's deepest point
};

Face draw_face() {
  Face f;
  const cv::Size size(240, 240);
  f.silhouette = cv::Mat::zeros(size, CV_8UC1);
  cv::ellipse(f.silhouette, {120, 120}, {80, 90}, 0, 0, 360, 255, cv::FILLED);
  const std::vector<cv::Point> cut{{25, 122}, {70, 140}, {25, 158}};
  cv::fillPoly(f.silhouette, std::vector<std::vector<cv::Point>>{cut}, 0);
  f.notch = {70, 140};
  f.eyes = cv::Mat::zeros(size, CV_8UC1);
  f.eye_centres = {{85, 96}, {154, 96}};  // 239 − 85 = 154: symmetric about x = 119.5
  for (const Eigen::Vector2d& c : f.eye_centres) {
    const cv::Point o(static_cast<int>(c.x()), static_cast<int>(c.y()));
    cv::circle(f.eyes, o, 9, 255, cv::FILLED);
    const std::vector<cv::Point> tip{o + cv::Point(0, -9), o + cv::Point(15, 0), o + cv::Point(0, 9)};
    cv::fillPoly(f.eyes, std::vector<std::vector<cv::Point>>{tip}, 255);
  }
  f.grey = cv::Mat::zeros(size, CV_8UC1);
  f.grey.setTo(170, f.silhouette);
  f.grey.setTo(40, f.eyes);
  return f;
}

TEST(BlockMatching, MirrorModeKeepsSymmetricPairsAndMovesAsymmetricFeatures) {
  const Face face = draw_face();
  cv::Mat grey_b, silhouette_b, eyes_b;
  cv::flip(face.grey, grey_b, 1);
  cv::flip(face.silhouette, silhouette_b, 1);
  cv::flip(face.eyes, eyes_b, 1);
  const double spacing = 1.0;
  auto contours = [&](const cv::Mat& silhouette, const cv::Mat& eyes) {
    std::vector<Contour> all = contours_of(silhouette, spacing);
    for (Contour& c : contours_of(eyes, spacing)) all.push_back(std::move(c));
    return all;
  };
  FeatureBlockOptions fa;
  const std::vector<FeatureBlock> a =
      select_feature_blocks(contours(face.silhouette, face.eyes), spacing, face.grey, fa);
  FeatureBlockOptions fb;
  fb.keep = 15;
  const std::vector<FeatureBlock> b =
      select_feature_blocks(contours(silhouette_b, eyes_b), spacing, grey_b, fb);
  ASSERT_EQ(a.size(), 5u);
  const BlockMatching got = match_blocks(a, b);  // mirror-aware by default
  const double mirror_line = 2 * 119.5;
  int eye_blocks = 0, notch_blocks = 0;
  for (const BlockMatch& m : got.matches) {
    const Eigen::Vector2d pa = a[m.a].position, pb = b[m.b].position;
    for (const Eigen::Vector2d& eye : face.eye_centres) {
      if ((pa - eye).norm() > 30) continue;
      ++eye_blocks;
      // Side to side: the B block is on the same eye (B's eye there is the mirror of A's other
      // eye, so its patch is matched through the mirror), and the path stays short.
      EXPECT_LT((pb - eye).norm(), 30) << "eye block " << pa.transpose() << " went to " << pb.transpose();
      EXPECT_TRUE(m.mirrored);
    }
    if ((pa - face.notch).norm() < 3) {
      ++notch_blocks;
      // The notch travels to its mirrored place, matched through the mirrored patch.
      const Eigen::Vector2d twin(mirror_line - pa.x(), pa.y());
      EXPECT_LT((pb - twin).norm(), 1.5) << "notch went to " << pb.transpose();
      EXPECT_TRUE(m.mirrored);
    }
  }
  EXPECT_GE(eye_blocks, 2) << "both eye tips are blocks and matched";
  EXPECT_EQ(notch_blocks, 1) << "the notch is a block and matched";
  for (std::size_t i = 0; i < got.matches.size(); ++i)
    for (std::size_t k = i + 1; k < got.matches.size(); ++k)
      EXPECT_FALSE(segments_cross(a[got.matches[i].a].position, b[got.matches[i].b].position,
                                  a[got.matches[k].a].position, b[got.matches[k].b].position));
}

}  // namespace
}  // namespace charanim
