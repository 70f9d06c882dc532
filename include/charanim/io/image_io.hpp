#pragma once
// Reading pictures. Any format OpenCV decodes (JPEG, PNG, BMP, TIFF, WebP, PNM, …) at 8 or 16
// bits, grey, grey + alpha, BGR or BGRA, is normalised to an Image (8-bit BGR + optional alpha).
// The pixel count is checked against a limit from the file's header, before anything is decoded,
// so a decompression bomb is refused cheaply.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

#include "charanim/core/image.hpp"

namespace charanim {

struct ReadOptions {
  std::int64_t max_pixels = 64'000'000;  // refuse pictures with more pixels than this (64 MP)
  std::optional<std::string> validate() const;
};

// What a file's header says, without decoding the pixels.
struct ImageHeader {
  std::string format;  // "png", "jpeg", "bmp", "gif", "webp", "tiff"
  int width = 0;
  int height = 0;
};

// Reads the header of an in-memory file. nullopt when the bytes are not a format this function
// knows (OpenCV may still decode it; its own limit applies then).
std::optional<ImageHeader> probe_header(std::span<const std::uint8_t> bytes);

// Reads and normalises a picture. Throws Error(input) naming the file and the problem.
Image read_image(const std::filesystem::path& path, const ReadOptions& options = {});

// Decodes an in-memory file; `name` is used in messages.
Image decode_image(std::span<const std::uint8_t> bytes, const std::string& name,
                   const ReadOptions& options = {});

// Writes an 8-bit picture (1, 3 or 4 channels) as PNG, atomically. Throws Error(input) when the
// folder is missing or not writable.
void write_png(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace charanim
