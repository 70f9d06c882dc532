#include "charanim/extract/character_regions.hpp"

#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace charanim {
namespace {

// A 200 × 150 picture with a known character: a figure of two regions (a dark red body and a
// yellow head) in the middle of a textured blue-grey background, and the phase map that goes
// with it (0 background, 1 body, 2 head), as Chan–Vese would give it.
struct Scene {
  cv::Mat bgr, phases, character;  // character: CV_8U 255 on the figure
  cv::Rect box;                    // the figure's bounding box
};

Scene make_scene() {
  Scene s;
  s.bgr = cv::Mat(150, 200, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(s.bgr, cv::RNG::UNIFORM, cv::Scalar(170, 150, 130), cv::Scalar(190, 170, 150));
  s.phases = cv::Mat(s.bgr.size(), CV_32S, cv::Scalar(0));
  s.character = cv::Mat(s.bgr.size(), CV_8U, cv::Scalar(0));
  cv::Mat body(s.bgr.size(), CV_8U, cv::Scalar(0)), head(s.bgr.size(), CV_8U, cv::Scalar(0));
  cv::rectangle(body, cv::Rect(80, 60, 40, 60), cv::Scalar(255), cv::FILLED);
  cv::circle(head, {100, 45}, 14, cv::Scalar(255), cv::FILLED);
  head &= ~body;
  s.bgr.setTo(cv::Scalar(30, 30, 170), body);
  s.bgr.setTo(cv::Scalar(40, 210, 230), head);
  s.phases.setTo(1, body);
  s.phases.setTo(2, head);
  s.character = body | head;
  std::vector<cv::Point> pts;
  cv::findNonZero(s.character, pts);
  s.box = cv::boundingRect(pts);
  return s;
}

TEST(CharacterRegions, FindTheFigureOnItsBackground) {
  const Scene s = make_scene();
  const CharacterRegions r = find_character_regions(s.bgr, s.phases, CharacterRegionOptions{});
  EXPECT_EQ(r.background_phase, 0);
  ASSERT_EQ(r.info.size(), 3u);  // the background, the body, the head
  int chosen = 0;
  for (const RegionInfo& info : r.info) {
    EXPECT_EQ(info.background, info.phase == 0) << "region " << info.label;
    EXPECT_EQ(info.character, info.phase != 0) << "region " << info.label;
    if (info.character) EXPECT_GT(info.score, 0.2) << "region " << info.label;
    chosen += info.character ? 1 : 0;
  }
  EXPECT_EQ(chosen, 2);
  EXPECT_EQ(r.box, s.box);
  EXPECT_EQ(cv::countNonZero(r.character != s.character), 0);
  EXPECT_EQ(cv::countNonZero(r.background != ~s.character), 0);
  // The strict choice holds the most character-like part of the figure, inside the loose box.
  ASSERT_GT(r.strict_box.area(), 0);
  EXPECT_EQ(r.strict_box & r.box, r.strict_box);
  // The prior is higher on the figure than on the background.
  EXPECT_GT(cv::mean(r.prior, s.character)[0], 2 * cv::mean(r.prior, ~s.character)[0]);
}

// A picture with nothing but its background: no region stands out, no box.
TEST(CharacterRegions, NoneOnABackgroundAlone) {
  cv::Mat bgr(120, 160, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(bgr, cv::RNG::UNIFORM, cv::Scalar(170, 150, 130), cv::Scalar(190, 170, 150));
  const cv::Mat phases(bgr.size(), CV_32S, cv::Scalar(0));
  const CharacterRegions r = find_character_regions(bgr, phases, CharacterRegionOptions{});
  EXPECT_EQ(r.box.area(), 0);
  EXPECT_EQ(r.strict_box.area(), 0);
  EXPECT_EQ(cv::countNonZero(r.character), 0);
}

TEST(CharacterRegions, OptionsAreValidated) {
  CharacterRegionOptions o;
  EXPECT_FALSE(o.validate());
  o.select_ratio = 1.5;
  EXPECT_TRUE(o.validate());
}

}  // namespace
}  // namespace charanim
