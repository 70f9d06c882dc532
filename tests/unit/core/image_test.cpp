#include "charanim/core/image.hpp"

#include <gtest/gtest.h>

#include "charanim/core/anchors.hpp"
#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {
namespace {

TEST(Image, ToBgraCarriesAlphaAndDefaultsToOpaque) {
  cv::Mat bgr(2, 3, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat alpha(2, 3, CV_8UC1, cv::Scalar(77));
  cv::Mat with = to_bgra(bgr, alpha);
  EXPECT_EQ(with.at<cv::Vec4b>(1, 2), cv::Vec4b(1, 2, 3, 77));
  cv::Mat without = to_bgra(bgr, cv::Mat());
  EXPECT_EQ(without.at<cv::Vec4b>(0, 0), cv::Vec4b(1, 2, 3, 255));
  EXPECT_NE(with.data, bgr.data);
}

TEST(Image, IsConstant) {
  cv::Mat a(4, 4, CV_8UC1, cv::Scalar(255));
  EXPECT_TRUE(is_constant(a, 255));
  a.at<uchar>(2, 3) = 254;
  EXPECT_FALSE(is_constant(a, 255));
}

TEST(Anchors, AppendAndReverse) {
  Anchors a{Eigen::MatrixX2d::Zero(2, 2), Eigen::MatrixX2d::Ones(2, 2), Eigen::VectorXd::Ones(2)};
  Anchors b{Eigen::MatrixX2d::Constant(1, 2, 5), Eigen::MatrixX2d::Constant(1, 2, 6),
            Eigen::VectorXd::Constant(1, 0.5)};
  a.append(b);
  ASSERT_EQ(a.size(), 3);
  EXPECT_EQ(a.from(2, 0), 5);
  EXPECT_EQ(a.weight(2), 0.5);
  const Anchors r = a.reversed();
  EXPECT_EQ(r.from(2, 1), 6);
  EXPECT_EQ(r.displacement()(0, 0), -1);
}

struct DemoOptions {
  int count = 3;
  double rate = 1.0;
  std::optional<std::string> validate() const {
    return first_problem({check_range("count", count, 1, 10), check_range("rate", rate, 0.0, 2.0)});
  }
};

TEST(Options, ValidationNamesTheBadField) {
  DemoOptions ok;
  EXPECT_FALSE(ok.validate());
  DemoOptions bad_count;
  bad_count.count = 0;
  ASSERT_TRUE(bad_count.validate());
  EXPECT_NE(bad_count.validate()->find("count"), std::string::npos);
  DemoOptions nan_rate;
  nan_rate.rate = std::nan("");
  ASSERT_TRUE(nan_rate.validate());
  EXPECT_NE(nan_rate.validate()->find("finite"), std::string::npos);
  try {
    ensure_valid(bad_count);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::usage);
    EXPECT_EQ(e.exit_code(), 2);
  }
}

}  // namespace
}  // namespace charanim
