#include "charanim/extract/edge_proposals.hpp"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

double box_iou(const cv::Rect& a, const cv::Rect& b) {
  return static_cast<double>((a & b).area()) / (a | b).area();
}

// The picture at the box choice's size (200 px long side), as extract_character makes it.
cv::Mat at_choice_size(const cv::Mat& bgr) {
  const double s = 200.0 / std::max(bgr.cols, bgr.rows);
  cv::Mat out;
  cv::resize(bgr, out, cv::Size(static_cast<int>(std::lround(bgr.cols * s)), static_cast<int>(std::lround(bgr.rows * s))),
             0, 0, cv::INTER_AREA);
  return out;
}

TEST(EdgeProposals, EdgeMapIsThinAndOrientedAcrossTheStep) {
  // A vertical step: one thin line of edge pixels, its normal horizontal (orientation 0 or π).
  cv::Mat bgr(60, 80, CV_8UC3, cv::Scalar(40, 40, 40));
  bgr(cv::Rect(40, 0, 40, 60)).setTo(cv::Scalar(220, 220, 220));
  cv::Mat orientation;
  const cv::Mat e = proposal_edges(bgr, 2.0, &orientation);
  ASSERT_EQ(e.type(), CV_32F);
  ASSERT_EQ(orientation.size(), bgr.size());
  for (int y = 5; y < 55; ++y) {
    int on = 0;
    for (int x = 0; x < 80; ++x) {
      const float v = e.at<float>(y, x);
      ASSERT_GE(v, 0.f);
      ASSERT_LE(v, 1.f);
      if (v > 0.5f) {
        ++on;
        EXPECT_NEAR(x, 39.5, 1.5) << "row " << y;
        const float o = orientation.at<float>(y, x);
        EXPECT_TRUE(o < 0.1f || o > CV_PI - 0.1f) << "row " << y << " orientation " << o;
      }
    }
    EXPECT_GE(on, 1) << "row " << y;
    EXPECT_LE(on, 2) << "row " << y;  // thinned: one pixel, two where the step falls between
  }
}

TEST(EdgeProposals, NoneOnAPictureWithoutEdges) {
  const cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(90, 120, 150));
  EXPECT_TRUE(edge_box_proposals(flat, EdgeProposalOptions{}).empty());
  EdgeProposalOptions none;
  none.count = 0;
  const test::SyntheticCharacter c = test::make_synthetic_character();
  EXPECT_TRUE(edge_box_proposals(c.bgr, none).empty());
}

TEST(EdgeProposals, OptionsAreChecked) {
  EdgeProposalOptions o;
  EXPECT_FALSE(o.validate());
  o.count = -1;
  EXPECT_TRUE(o.validate());
  EXPECT_THROW(edge_box_proposals(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)), o), Error);
}

// A cartoon dancer pasted in front of a lit rock face: the colour regions, and every box centred
// in the frame, hold both; one of the two proposals holds the dancer alone. The proposals keep
// to their limits: sizes between the shares, one side of the frame at most, distinct boxes.
TEST(EdgeProposals, OutlinedCharacterBesideALitRockIsProposedAlone) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const std::string name = "composites/composite_tuxpaint_woman_dancing";
  const cv::Mat bgr = cv::imread((data / (name + ".jpg")).string(), cv::IMREAD_COLOR);
  const cv::Mat mask = cv::imread((data / (name + ".mask.png")).string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(bgr.empty() || mask.empty());
  const cv::Mat small = at_choice_size(bgr);
  cv::Mat small_mask;
  cv::resize(mask, small_mask, small.size(), 0, 0, cv::INTER_AREA);
  std::vector<cv::Point> pts;
  cv::findNonZero(small_mask >= 128, pts);
  const cv::Rect truth = cv::boundingRect(pts);
  const EdgeProposalOptions o;
  const std::vector<cv::Rect> boxes = edge_box_proposals(small, o);
  ASSERT_EQ(boxes.size(), 2u);
  double best = 0;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const cv::Rect& b = boxes[i];
    best = std::max(best, box_iou(b, truth));
    EXPECT_GE(b.area(), 0.05 * small.total());  // the smallest share a proposal may have
    EXPECT_LE(b.area(), 0.5 * small.total());  // and the largest
    const int sides = (b.x <= 1) + (b.y <= 1) + (b.x + b.width >= small.cols - 1) +
                      (b.y + b.height >= small.rows - 1);
    EXPECT_LE(sides, 1);
    for (std::size_t j = 0; j < i; ++j) EXPECT_LE(box_iou(boxes[j], b), 0.5);
  }
  EXPECT_GE(best, 0.6);
}

}  // namespace
}  // namespace charanim
