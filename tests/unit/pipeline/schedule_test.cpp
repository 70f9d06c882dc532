#include "charanim/pipeline/schedule.hpp"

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
