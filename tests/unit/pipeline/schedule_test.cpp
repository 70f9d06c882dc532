#include "charanim/pipeline/schedule.hpp"

#include <algorithm>

#include <gtest/gtest.h>

#include "charanim/pipeline/animate.hpp"

namespace charanim {
namespace {

TEST(Schedule, PingPongStartsAtAReachesBAndLoops) {
  const auto t = pingpong_times(24);
  ASSERT_EQ(t.size(), 24u);
  EXPECT_EQ(t[0], 0.0);
  EXPECT_EQ(t[12], 1.0);
  EXPECT_NEAR(t[23], t[1], 1e-12) << "symmetric, so the loop closes without a jump";
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(std::abs(t[i] - t[i - 1]), 1.0 / 12, 1e-12);
}

TEST(Schedule, DefaultIsPingPong) {
  Schedule s;
  EXPECT_EQ(schedule_times(s), pingpong_times(24));
  EXPECT_EQ(s.loop_count(), 0);
  EXPECT_DOUBLE_EQ(s.effective_fps(), 12.0);
}

TEST(Schedule, HoldRepeatsBothKeyPosesWithinTheFrameCount) {
  Schedule s;
  s.frames = 14;
  s.hold = 2;  // 10 moving frames: 0 .2 .4 .6 .8 1 .8 .6 .4 .2
  const auto t = schedule_times(s);
  ASSERT_EQ(t.size(), 14u);
  EXPECT_EQ(std::count(t.begin(), t.end(), 0.0), 3);
  EXPECT_EQ(std::count(t.begin(), t.end(), 1.0), 3);
  EXPECT_EQ(t[0], 0.0);
  EXPECT_EQ(t[2], 0.0);
  EXPECT_NEAR(t[3], 0.2, 1e-12);
  EXPECT_NEAR(t.back(), 0.2, 1e-12) << "still loops seamlessly";
}

TEST(Schedule, ForwardAndOnceRunFromAToB) {
  Schedule s;
  s.frames = 5;
  s.loop = LoopMode::forward;
  EXPECT_EQ(schedule_times(s), (std::vector<double>{0, 0.25, 0.5, 0.75, 1}));
  EXPECT_EQ(s.loop_count(), 0);
  s.loop = LoopMode::once;
  s.hold = 1;
  EXPECT_EQ(schedule_times(s), (std::vector<double>{0, 0, 0.5, 1, 1}));
  EXPECT_EQ(s.loop_count(), 1);
}

TEST(Schedule, SmoothEasingIsSmoothstepAndKeepsTheEnds) {
  Schedule s;
  s.frames = 5;
  s.loop = LoopMode::forward;
  s.easing = Easing::smooth;
  const auto t = schedule_times(s);
  EXPECT_EQ(t.front(), 0.0);
  EXPECT_EQ(t.back(), 1.0);
  EXPECT_NEAR(t[1], 0.25 * 0.25 * (3 - 0.5), 1e-12);
  EXPECT_NEAR(t[2], 0.5, 1e-12);
  EXPECT_LT(t[1] - t[0], t[2] - t[1]) << "starts slowly";
}

TEST(Schedule, DurationSetsTheRate) {
  Schedule s;
  s.frames = 48;
  s.duration = 2;
  EXPECT_DOUBLE_EQ(s.effective_fps(), 24.0);
  EXPECT_FALSE(s.validate());
  s.duration = 1000;  // 0.048 fps
  EXPECT_TRUE(s.validate());
  s = Schedule{};
  s.hold = 12;  // nothing left to move
  EXPECT_TRUE(s.validate());
  EXPECT_EQ(parse_loop_mode("once"), LoopMode::once);
  EXPECT_FALSE(parse_loop_mode("twice"));
  EXPECT_EQ(parse_easing("smooth"), Easing::smooth);
}

TEST(AnimateOptions, Validation) {
  AnimateOptions o;
  EXPECT_FALSE(o.validate());
  o.schedule.frames = 1;
  EXPECT_TRUE(o.validate());
  o = AnimateOptions{};
  o.schedule.fps = std::nan("");
  EXPECT_TRUE(o.validate());
  o = AnimateOptions{};
  o.read.max_pixels = 0;
  EXPECT_TRUE(o.validate());
}

}  // namespace
}  // namespace charanim
