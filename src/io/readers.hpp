#pragma once
// The decoders of image_io.cpp that live in their own files: GIF (giflib) and HEIF / AVIF
// (libheif). Each throws Error(input) with `what` ("cannot read 'NAME': ") before its message.

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <opencv2/core.hpp>

#include "charanim/io/image_io.hpp"

namespace charanim::detail {

// A single-frame GIF's picture on its logical screen: BGRA where it has transparency (the
// transparent index, or screen outside the frame), else BGR. A second frame is refused.
cv::Mat decode_gif(std::span<const std::uint8_t> bytes, const std::string& what,
                   std::int64_t max_pixels);

// True when the bytes start like an ISO base media file whose brands libheif knows (HEIC, HEIF,
// AVIF), whether or not the rest can be read.
bool looks_like_heif(std::span<const std::uint8_t> bytes);

// The primary image's size ("heif" or "avif"), from the boxes only, after the rotation the file
// asks for; nullopt when libheif cannot parse the boxes.
std::optional<ImageHeader> probe_heif(std::span<const std::uint8_t> bytes);

struct HeifPicture {
  cv::Mat pixels;   // CV_8UC3 BGR or CV_8UC4 BGRA, rotated and mirrored as the file says
  std::string icc;  // the colour profile (an nclx box's primaries made into one), empty for sRGB
};

// Decodes the primary image after checking its size from the header against `max_pixels`.
HeifPicture decode_heif(std::span<const std::uint8_t> bytes, const std::string& what,
                        std::int64_t max_pixels);

}  // namespace charanim::detail
