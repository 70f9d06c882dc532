#include "charanim/io/image_io.hpp"

#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "charanim/core/error.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {
namespace fs = std::filesystem;

void write_bytes(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::uint8_t> encode(const cv::Mat& m, const std::string& ext) {
  std::vector<std::uint8_t> buf;
  EXPECT_TRUE(cv::imencode(ext, m, buf));
  return buf;
}

// Expects read_image to throw Error(input) with a message naming the file.
void expect_input_error(const fs::path& p, const std::string& words) {
  try {
    read_image(p);
    FAIL() << "no error for " << p;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::input) << e.what();
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(words), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos);
  }
}

// A PNG signature and IHDR chunk claiming 100000 × 100000 pixels, and nothing else.
std::vector<std::uint8_t> png_bomb_header() {
  std::vector<std::uint8_t> b = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13,
                                 'I',  'H', 'D', 'R'};
  for (std::uint32_t v : {100000u, 100000u}) {
    b.push_back(static_cast<std::uint8_t>(v >> 24));
    b.push_back(static_cast<std::uint8_t>(v >> 16));
    b.push_back(static_cast<std::uint8_t>(v >> 8));
    b.push_back(static_cast<std::uint8_t>(v));
  }
  b.insert(b.end(), {8, 6, 0, 0, 0, 0, 0, 0, 0});  // depth, colour type, …, CRC (not checked)
  return b;
}

TEST(ReadImage, MissingFile) {
  test::ScratchDir dir;
  expect_input_error(dir / "nothing.png", "no such file");
}

TEST(ReadImage, EmptyFile) {
  test::ScratchDir dir;
  write_bytes(dir / "empty.png", {});
  expect_input_error(dir / "empty.png", "empty");
}

TEST(ReadImage, TextNamedPng) {
  test::ScratchDir dir;
  const std::string text = "this is not a picture\n";
  write_bytes(dir / "text.png", std::vector<std::uint8_t>(text.begin(), text.end()));
  expect_input_error(dir / "text.png", "not a picture");
}

TEST(ReadImage, TruncatedPng) {
  test::ScratchDir dir;
  cv::Mat m(64, 64, CV_8UC3);
  cv::randu(m, 0, 255);
  std::vector<std::uint8_t> bytes = encode(m, ".png");
  bytes.resize(bytes.size() / 2);
  write_bytes(dir / "cut.png", bytes);
  expect_input_error(dir / "cut.png", "truncated");
}

TEST(ReadImage, TruncatedJpeg) {
  test::ScratchDir dir;
  cv::Mat m(64, 64, CV_8UC3);
  cv::randu(m, 0, 255);
  std::vector<std::uint8_t> bytes = encode(m, ".jpg");
  bytes.resize(bytes.size() / 2);
  write_bytes(dir / "cut.jpg", bytes);
  expect_input_error(dir / "cut.jpg", "truncated");
}

TEST(ReadImage, DecompressionBombIsRefusedFromTheHeader) {
  test::ScratchDir dir;
  write_bytes(dir / "bomb.png", png_bomb_header());
  expect_input_error(dir / "bomb.png", "100000x100000");
}

TEST(ReadImage, PixelLimitIsAnOption) {
  test::ScratchDir dir;
  cv::Mat m(100, 100, CV_8UC3, cv::Scalar(1, 2, 3));
  write_bytes(dir / "small.png", encode(m, ".png"));
  ReadOptions tight;
  tight.max_pixels = 9999;
  EXPECT_THROW(read_image(dir / "small.png", tight), Error);
  ReadOptions loose;
  loose.max_pixels = 10000;
  EXPECT_EQ(read_image(dir / "small.png", loose).size(), cv::Size(100, 100));
}

TEST(ProbeHeader, KnownFormats) {
  cv::Mat m(37, 53, CV_8UC3, cv::Scalar(9, 8, 7));
  for (const std::string ext : {".png", ".jpg", ".bmp", ".tiff", ".webp"}) {
    const std::vector<std::uint8_t> bytes = encode(m, ext);
    const auto h = probe_header(bytes);
    ASSERT_TRUE(h) << ext;
    EXPECT_EQ(h->width, 53) << ext;
    EXPECT_EQ(h->height, 37) << ext;
  }
  const std::string text = "hello";
  EXPECT_FALSE(probe_header(std::vector<std::uint8_t>(text.begin(), text.end())));
}

TEST(ReadImage, NormalisesDepthsAndChannels) {
  test::ScratchDir dir;
  // 16-bit grey.
  cv::Mat grey16(10, 12, CV_16UC1, cv::Scalar(65535));
  write_bytes(dir / "g16.png", encode(grey16, ".png"));
  Image a = read_image(dir / "g16.png");
  EXPECT_EQ(a.bgr.type(), CV_8UC3);
  EXPECT_EQ(a.bgr.at<cv::Vec3b>(3, 3), cv::Vec3b(255, 255, 255));
  EXPECT_FALSE(a.has_alpha());
  // BGRA with a transparent corner.
  cv::Mat bgra(10, 12, CV_8UC4, cv::Scalar(10, 20, 30, 255));
  bgra.at<cv::Vec4b>(0, 0) = cv::Vec4b(10, 20, 30, 0);
  write_bytes(dir / "rgba.png", encode(bgra, ".png"));
  Image b = read_image(dir / "rgba.png");
  ASSERT_TRUE(b.has_alpha());
  EXPECT_EQ(b.alpha.at<uchar>(0, 0), 0);
  EXPECT_EQ(b.alpha.at<uchar>(5, 5), 255);
  EXPECT_EQ(b.bgr.at<cv::Vec3b>(5, 5), cv::Vec3b(10, 20, 30));
}

TEST(WritePng, MissingFolderIsAnInputError) {
  test::ScratchDir dir;
  cv::Mat m(4, 4, CV_8UC3, cv::Scalar(0));
  EXPECT_THROW(write_png(dir / "no" / "such" / "x.png", m), Error);
  write_png(dir / "x.png", m);
  EXPECT_EQ(dir.files(), std::vector<std::string>{"x.png"});
}

}  // namespace
}  // namespace charanim
