#include "charanim/pipeline/animate_image.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "charanim/core/error.hpp"
#include "charanim/pipeline/face_reader.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

using test::ScratchDir;

AnimateOptions quick_options() {
  AnimateOptions o;
  o.schedule.frames = 3;
  o.face.model_path = kNoFaceModel;
  return o;
}

Image synthetic_picture() {
  Image image;
  image.bgr = test::make_synthetic_character({120, 100}).bgr;
  return image;
}

TEST(AnimateImage, FramesAreThePngFramesOfAnimateFile) {
  ScratchDir dir;
  const Image image = synthetic_picture();
  ASSERT_TRUE(cv::imwrite((dir / "in.png").string(), image.bgr));
  NullProgress quiet;
  const AnimateReport from_file =
      animate_file(dir / "in.png", dir / "f.png", quick_options(), quiet);
  std::vector<cv::Mat> frames;
  const AnimateReport from_memory = animate_image(
      image, [&frames](const cv::Mat& f) { frames.push_back(f); }, quick_options(), quiet);
  ASSERT_EQ(frames.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const cv::Mat png =
        cv::imread((dir / ("f-00" + std::to_string(i) + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(frames[i].type(), png.type());
    EXPECT_EQ(cv::norm(frames[i], png, cv::NORM_INF), 0) << "frame " << i;
  }
  EXPECT_EQ(from_memory.anchors, from_file.anchors);
  EXPECT_EQ(from_memory.fit_forward.rms_px, from_file.fit_forward.rms_px);
  EXPECT_EQ(from_memory.output_format, "frames");
  EXPECT_TRUE(from_memory.input_path.empty());
}

TEST(AnimateImage, WritesTheFileAnimateFileWrites) {
  ScratchDir dir;
  const Image image = synthetic_picture();
  ASSERT_TRUE(cv::imwrite((dir / "in.png").string(), image.bgr));
  NullProgress quiet;
  animate_file(dir / "in.png", dir / "file.gif", quick_options(), quiet);
  const AnimateReport r = animate_image(image, dir / "memory.gif", quick_options(), quiet);
  EXPECT_EQ(r.output_format, "gif");
  EXPECT_EQ(test::slurp(dir / "memory.gif"), test::slurp(dir / "file.gif"));
  EXPECT_THROW(animate_image(image, dir / "missing" / "x.gif", quick_options(), quiet), Error);
}

TEST(AnimateImage, RefusesWhatNoReadPictureIs) {
  const auto code = [](const Image& image, const ReadOptions& read = {}) {
    try {
      check_image(image, read);
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::internal;  // accepted
  };
  Image image = synthetic_picture();
  EXPECT_EQ(code(image), ErrorCode::internal);
  EXPECT_EQ(code(Image{}), ErrorCode::input);
  Image grey;
  grey.bgr = cv::Mat(8, 8, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(code(grey), ErrorCode::input);
  Image odd_alpha = image;
  odd_alpha.alpha = cv::Mat(4, 4, CV_8UC1, cv::Scalar(255));
  EXPECT_EQ(code(odd_alpha), ErrorCode::input);
  ReadOptions small;
  small.max_pixels = 1000;
  EXPECT_EQ(code(image, small), ErrorCode::input);
}

TEST(AnimateImage, MemoryBudgetCountsTheFramesKept) {
  AnimateOptions o = quick_options();
  o.schedule.frames = 100000;
  o.memory.max_mb = 200;
  NullProgress quiet;
  try {
    animate_image(
        synthetic_picture(), [](const cv::Mat&) {}, o, quiet);
    FAIL() << "100000 frames kept are over 200 MiB";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::input);
    EXPECT_NE(std::string(e.what()).find("fewer frames"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace charanim
