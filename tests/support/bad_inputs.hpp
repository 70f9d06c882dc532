#pragma once
// A corpus of hostile and unusual inputs, generated in code (nothing binary is committed):
// broken pictures, pictures at the edges of what is valid, and bad JSON for --handles and
// --config. tests/e2e/bad_input_test.cpp runs the CLI on every entry; fuzz/seeds_main.cpp writes
// the entries as the fuzzers' seed corpora. Everything is deterministic (seeded).
//
// No GoogleTest here: the fuzz build links this file too.

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace charanim::test {

enum class CorpusKind {
  picture,  // given as INPUT (or as --second-pose)
  handles,  // given as --handles
  config,   // given as --config
};

struct CorpusFile {
  std::string name;   // file name with its extension, e.g. "png_bad_crc.png"
  CorpusKind kind;
  std::string bytes;  // the whole file
  std::string what;   // one line: what is wrong or unusual about it
};

// Broken and unusual pictures: empty, random bytes, text named .png / .jpg, truncated PNG and
// JPEG, a PNG with a bad CRC, PNG and JPEG headers claiming huge sizes (decompression bombs),
// 1×1, 1×5000 and 5000×1, 16-bit, grey, grey + alpha, palette, CMYK JPEG, an animated GIF and a
// single-frame one, HEIC and AVIF (good, truncated, and headers claiming huge sizes), a JPEG with
// EXIF orientation 6 and one with 9 (not an orientation), a JPEG with a corrupt ICC profile, fully
// transparent RGBA, uniform, all character (no background), and a picture fit to animate
// ("good.png", kSmallSize) with a second pose of a different size ("second_pose_wrong_size.png").
std::vector<CorpusFile> bad_pictures();

// Handles and config files: malformed, truncated and huge (over the 16 MiB limit), plus configs
// with NaN-like, negative, zero and huge values. Handles are for a picture of kSmallSize.
// With `include_huge` false the two files over 16 MiB are left out (fuzz seeds).
std::vector<CorpusFile> bad_json(bool include_huge = true);

// The size of the small pictures fit to animate in the corpus (kept small so that every run
// takes well under a second in Release).
inline const cv::Size kSmallSize{96, 80};

// The synthetic character of test_support (same drawing), kept here so that this file stands
// alone: a two-tone figure on a textured background, and its mask.
void draw_character(cv::Size size, cv::Mat& bgr, cv::Mat& mask);

// Encoders the corpus is made with. Each returns the file's bytes.
std::string encode_png(const cv::Mat& image);                 // 8/16-bit, 1/3/4 channels
std::string encode_jpeg(const cv::Mat& image, int quality = 90);
std::string encode_png_palette(const cv::Mat& bgr);           // 8-bit palette (6×6×6 cube)
std::string encode_png_grey_alpha(const cv::Mat& grey, const cv::Mat& alpha);
std::string encode_jpeg_cmyk(const cv::Mat& bgr);             // Adobe (inverted) CMYK
std::string encode_jpeg_444(const cv::Mat& bgr);              // quality 95, no chroma subsampling
std::string encode_gif(const std::vector<cv::Mat>& bgr_frames);  // animated, 6×6×6 palette
// HEIC (HEVC) or AVIF (AV1) through libheif, from BGR or BGRA (alpha kept), with irot / imir boxes
// for an EXIF-style `orientation` (1–8): the stored pixels are `image`, shown turned. With
// `primaries` (H.273 ColourPrimaries, e.g. 12 for Display P3) an nclx colour box says so.
std::string encode_heif(const cv::Mat& image, bool avif, int orientation = 1, int quality = 90,
                        int primaries = 0);

// Metadata put into encoded files: an EXIF block ("Exif\0\0" and a little-endian TIFF structure
// whose first directory holds Orientation), a JPEG with a marker segment added after SOI (and
// APP0), a PNG with a chunk added after IHDR.
std::string exif_orientation_block(int orientation);
std::string jpeg_with_segment(const std::string& jpeg, int marker, const std::string& payload);
std::string png_with_chunk(const std::string& png, const std::string& type,
                           const std::string& data);

// Writes `files` into `folder` (created if needed).
void write_corpus(const std::filesystem::path& folder, const std::vector<CorpusFile>& files);

}  // namespace charanim::test
