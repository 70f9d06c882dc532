#include "charanim/correspond/feature_blocks.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "charanim/contour/contour.hpp"
#include "charanim/core/error.hpp"
#include "charanim/correspond/tchebichef.hpp"

namespace charanim {
namespace {

// Traced, lightly smoothed, clockwise, resampled at `spacing`: what the correspondence stage feeds in.
Contour prepared(const cv::Mat& mask, double spacing) {
  Contour c = smooth_closed(trace_outer_contour(mask), 1);
  if (signed_area2(c) < 0) c = c.colwise().reverse().eval();
  return resample_closed(c, static_cast<int>(std::lround(perimeter(c) / spacing)));
}

struct Star {
  cv::Mat mask;
  std::vector<Eigen::Vector2d> tips;
};

Star five_point_star() {
  Star s;
  s.mask = cv::Mat::zeros(220, 220, CV_8UC1);
  std::vector<cv::Point> poly;
  for (int k = 0; k < 10; ++k) {
    const double angle = -M_PI / 2 + k * M_PI / 5;
    const double r = (k % 2 == 0) ? 80.0 : 32.0;
    const Eigen::Vector2d p(110 + r * std::cos(angle), 112 + r * std::sin(angle));
    poly.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
    if (k % 2 == 0) s.tips.push_back(p);
  }
  cv::fillPoly(s.mask, std::vector<std::vector<cv::Point>>{poly}, 255, cv::LINE_8);
  return s;
}

TEST(FeatureBlocks, StarTipsAreTheFiveBlocks) {
  const Star star = five_point_star();
  const double spacing = 1.0;
  FeatureBlockOptions options;  // the defaults: keep 5, suppression 20 px
  const std::vector<FeatureBlock> blocks =
      select_feature_blocks({prepared(star.mask, spacing)}, spacing, star.mask, options);
  ASSERT_EQ(blocks.size(), 5u);
  std::vector<bool> found(5, false);
  for (const FeatureBlock& b : blocks) {
    int nearest = 0;
    for (int t = 1; t < 5; ++t)
      if ((star.tips[t] - b.position).norm() < (star.tips[nearest] - b.position).norm()) nearest = t;
    EXPECT_LT((star.tips[nearest] - b.position).norm(), 4.0) << b.position.transpose();
    EXPECT_FALSE(found[nearest]) << "two blocks on one tip";
    found[nearest] = true;
    EXPECT_GT(b.curvature, 0) << "tips are convex on a clockwise contour";
    EXPECT_NEAR(b.score, std::abs(b.curvature) * b.dissimilarity, 1e-12);
    EXPECT_GT(b.dissimilarity, 0);
    EXPECT_EQ(b.count, 24);  // block_length_px / spacing
    EXPECT_EQ(b.moments.rows(), 7);  // moments up to order 6
    EXPECT_NEAR(b.moments.norm(), 1.0, 1e-9);
  }
  for (std::size_t i = 1; i < blocks.size(); ++i) EXPECT_GE(blocks[i - 1].score, blocks[i].score);
}

TEST(FeatureBlocks, NonMaximumSuppressionHolds) {
  const Star star = five_point_star();
  for (double suppression : {0.0, 20.0, 60.0, 120.0}) {
    FeatureBlockOptions options;
    options.keep = 12;
    options.suppression_px = suppression;
    const std::vector<FeatureBlock> blocks =
        select_feature_blocks({prepared(star.mask, 1.0)}, 1.0, star.mask, options);
    ASSERT_FALSE(blocks.empty());
    EXPECT_LE(blocks.size(), 12u);
    for (std::size_t i = 0; i < blocks.size(); ++i)
      for (std::size_t j = i + 1; j < blocks.size(); ++j)
        EXPECT_GE((blocks[i].position - blocks[j].position).norm(), suppression);
    // The best block is a tip whatever the suppression.
    double best_tip = 1e9;
    for (const auto& t : star.tips) best_tip = std::min(best_tip, (t - blocks[0].position).norm());
    EXPECT_LT(best_tip, 4.0);
    // Adjacent tips are 94 px apart and no three tips avoid adjacency: at most two at 120 px.
    if (suppression == 120.0) EXPECT_LE(blocks.size(), 3u);
  }
}

TEST(FeatureBlocks, BlockRunsWrapAroundTheContour) {
  const Star star = five_point_star();
  const Contour c = prepared(star.mask, 2.0);
  FeatureBlockOptions options;
  options.keep = 10;
  for (const FeatureBlock& b : select_feature_blocks({c, c}, 2.0, star.mask, options)) {
    EXPECT_EQ(b.count, 12);
    EXPECT_EQ(b.first, ((b.centre - 6) % c.rows() + c.rows()) % c.rows());
    // The refined position lies within half a sample of the centre sample.
    EXPECT_LE((b.position - c.row(b.centre).transpose()).norm(), 0.5 * 2.0 + 1e-9);
  }
}

TEST(FeatureBlocks, DescriptorIgnoresBrightnessAndContrastAndKnowsItsMirror) {
  cv::Mat grey(120, 160, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(grey, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(grey, grey, {0, 0}, 2.0);
  const Eigen::Vector2d at(40.3, 61.7);
  const Eigen::MatrixXd d = patch_descriptor(grey, at);
  EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  EXPECT_EQ(d(0, 0), 0.0) << "mean removed";

  cv::Mat brighter;
  grey.convertTo(brighter, CV_32F, 1.7, 20.0);
  EXPECT_LT(descriptor_distance(d, patch_descriptor(brighter, at), false), 1e-5);

  cv::Mat flipped;
  cv::flip(grey, flipped, 1);
  const Eigen::Vector2d mirrored_at(grey.cols - 1 - at.x(), at.y());
  const Eigen::MatrixXd m = patch_descriptor(flipped, mirrored_at);
  EXPECT_LT(descriptor_distance(d, m, true), 1e-5);
  EXPECT_GT(descriptor_distance(d, m, false), 0.1) << "a textured patch is not its own mirror";
  EXPECT_GT(descriptor_distance(d, patch_descriptor(grey, at + Eigen::Vector2d(30, 0)),
                                false),
            0.1);

  // A flat patch has no appearance.
  const cv::Mat flat(64, 64, CV_8UC1, cv::Scalar(90));
  EXPECT_EQ(patch_descriptor(flat, {30, 30}).norm(), 0.0);
}

TEST(FeatureBlocks, RejectsBadOptions) {
  FeatureBlockOptions options;
  options.block_length_px = 0;
  EXPECT_TRUE(options.validate().has_value());
  options = {};
  options.suppression_px = -1;
  EXPECT_TRUE(options.validate().has_value());
  options = {};
  options.keep = 0;
  EXPECT_TRUE(options.validate().has_value());
  EXPECT_FALSE(FeatureBlockOptions{}.validate().has_value());
  const cv::Mat grey(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(select_feature_blocks({}, 0.0, grey, {}), Error);
  EXPECT_TRUE(select_feature_blocks({}, 1.0, grey, {}).empty());
}

}  // namespace
}  // namespace charanim
