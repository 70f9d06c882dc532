#include "charanim/extract/chan_vese.hpp"

#include <cmath>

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

TEST(ChanVese, ASplitOfOneDomainStopsByTheToleranceAndLeavesTheRestAlone) {
  // The domain is the picture's right part, holding a disk; the left part is noise. Only the
  // domain's pixels count: the split must converge on its own pixels, well before
  // max_iterations, and φ outside the domain must stay as it started.
  cv::Mat disk;
  cv::Mat data = two_colour(&disk);
  cv::Mat noise(data.size(), CV_32FC3);
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
  const cv::Rect left(0, 0, 22, data.rows);
  noise(left).copyTo(data(left));
  cv::Mat domain(data.size(), CV_8U, cv::Scalar(255));
  domain(left).setTo(0);
  cv::Mat phi0(data.size(), CV_32F);
  for (int y = 0; y < phi0.rows; ++y)
    for (int x = 0; x < phi0.cols; ++x)
      phi0.at<float>(y, x) = static_cast<float>(std::sin(x * CV_PI / 5) * std::sin(y * CV_PI / 5));
  ChanVeseSummary s;
  const cv::Mat phi = chan_vese_two_phase(data, domain, phi0, ChanVeseOptions{}, &s);
  EXPECT_TRUE(s.converged) << s.message;
  EXPECT_LT(s.iterations, ChanVeseOptions{}.max_iterations / 2);
  EXPECT_EQ(cv::countNonZero(phi(left) != phi0(left)), 0);
  cv::Mat inside = (phi > 0) & domain;
  if (inside.at<std::uint8_t>(28, 45) == 0) inside = ~(phi > 0) & domain;
  // Exact away from the picture's frame (a few frame pixels, where the initial φ runs along the
  // edge, are still on their way when fewer than the tolerance's share change side per step).
  const cv::Rect away(1, 1, data.cols - 2, data.rows - 2);
  EXPECT_EQ(cv::countNonZero((inside != (disk & domain))(away)), 0)
      << s.message << " after " << s.iterations << " steps";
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
  o.max_iterations = 0;
  EXPECT_TRUE(o.validate());
}

}  // namespace
}  // namespace charanim
