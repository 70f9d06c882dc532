#include "charanim/extract/chan_vese.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace charanim {
namespace {

// Two flat colours (a disk on a background), as Chan–Vese data in [0,1].
cv::Mat two_colour(cv::Mat* disk_mask, double noise = 0.0) {
  cv::Mat bgr(60, 80, CV_32FC3, cv::Scalar(0.2f, 0.5f, 0.7f));
  cv::Mat disk(bgr.size(), CV_8U, cv::Scalar(0));
  cv::circle(disk, {45, 28}, 17, cv::Scalar(255), cv::FILLED);
  bgr.setTo(cv::Scalar(0.8f, 0.3f, 0.4f), disk);
  if (noise > 0) {
    cv::Mat n(bgr.size(), CV_32FC3);
    cv::RNG rng(7);
    rng.fill(n, cv::RNG::NORMAL, 0.0, noise);
    bgr += n;
  }
  if (disk_mask) *disk_mask = disk;
  return bgr;
}

TEST(ChanVese, EnergyNeverIncreases) {
  const cv::Mat data = two_colour(nullptr, 0.15);
  ChanVeseOptions o;
  o.tolerance = 0;  // run every iteration
  o.max_iterations = 80;
  ChanVeseSummary s;
  chan_vese_two_phase(data, cv::Mat(), cv::Mat(), o, &s);
  ASSERT_GE(s.energies.size(), 10u);
  for (size_t i = 1; i < s.energies.size(); ++i) EXPECT_LE(s.energies[i], s.energies[i - 1]) << "step " << i;
  EXPECT_LT(s.energies.back(), 0.8 * s.energies.front());
}

TEST(ChanVese, EnergyFunctionAgreesWithTheSolversRecord) {
  const cv::Mat data = two_colour(nullptr, 0.05);
  ChanVeseOptions o;
  ChanVeseSummary s;
  const cv::Mat phi = chan_vese_two_phase(data, cv::Mat(), cv::Mat(), o, &s);
  EXPECT_NEAR(chan_vese_energy(data, cv::Mat(), phi, o), s.energies.back(), 1e-6 * std::abs(s.energies.back()) + 1e-9);
}

TEST(ChanVese, TwoColourPictureIsSplitExactly) {
  cv::Mat disk;
  const cv::Mat data = two_colour(&disk);
  ChanVeseSummary s;
  const cv::Mat phi = chan_vese_two_phase(data, cv::Mat(), cv::Mat(), ChanVeseOptions{}, &s);
  cv::Mat inside = phi > 0;
  // Either phase may be the disk.
  if (inside.at<std::uint8_t>(28, 45) == 0) inside = ~inside;
  EXPECT_EQ(cv::countNonZero(inside != disk), 0) << s.message << " after " << s.iterations << " steps";
  EXPECT_TRUE(s.converged) << s.message;
}

TEST(ChanVese, RepeatedSplittingSeparatesFourColours) {
  // Two dark and two light colours: the first split is dark / light, the second splits each.
  cv::Mat data(64, 64, CV_32FC3);
  data(cv::Rect(0, 0, 32, 32)).setTo(cv::Scalar(0.1, 0.3, 0.5));
  data(cv::Rect(32, 0, 32, 32)).setTo(cv::Scalar(0.1, 0.7, 0.5));
  data(cv::Rect(0, 32, 32, 32)).setTo(cv::Scalar(0.9, 0.3, 0.5));
  data(cv::Rect(32, 32, 32, 32)).setTo(cv::Scalar(0.9, 0.7, 0.5));
  const cv::Mat phases = chan_vese_phases(data, ChanVeseOptions{}, 2);
  const int a = phases.at<int>(5, 5), b = phases.at<int>(5, 40), c = phases.at<int>(40, 5), d = phases.at<int>(40, 40);
  EXPECT_TRUE(a != b && a != c && a != d && b != c && b != d && c != d);
  EXPECT_EQ(cv::countNonZero(phases(cv::Rect(0, 0, 32, 32)) != a), 0);
  EXPECT_EQ(cv::countNonZero(phases(cv::Rect(32, 32, 32, 32)) != d), 0);
}

TEST(ChanVese, AUniformPhaseIsNotSplit) {
  cv::Mat data(48, 64, CV_32FC3, cv::Scalar(0.2, 0.4, 0.6));
  data(cv::Rect(0, 0, 20, 48)).setTo(cv::Scalar(0.8, 0.4, 0.6));
  const cv::Mat phases = chan_vese_phases(data, ChanVeseOptions{}, 2);
  const int a = phases.at<int>(10, 5), b = phases.at<int>(10, 40);
  EXPECT_NE(a, b);
  EXPECT_EQ(cv::countNonZero(phases(cv::Rect(0, 0, 20, 48)) != a), 0);
  EXPECT_EQ(cv::countNonZero(phases(cv::Rect(20, 0, 44, 48)) != b), 0);
}

TEST(ChanVese, OptionsAreValidated) {
  ChanVeseOptions o;
  EXPECT_FALSE(o.validate());
  o.dt = 0;
  EXPECT_TRUE(o.validate());
}

}  // namespace
}  // namespace charanim
