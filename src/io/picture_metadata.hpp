#pragma once
// What a picture file says about its pixels beside them: the EXIF orientation and the embedded
// ICC colour profile, found by walking the container's structure (JPEG markers, PNG chunks, the
// TIFF directory, WebP's RIFF chunks). Every offset is checked against the file's size: a
// hostile file gets "no metadata" or an Error, never a read outside it.

#include <cstdint>
#include <span>
#include <string>

#include <opencv2/core.hpp>

namespace charanim::detail {

struct PictureMetadata {
  int orientation = 1;  // EXIF / TIFF Orientation, 1–8 (1 when absent)
  std::string icc;      // the embedded ICC profile's bytes, empty when none
  // TIFF: offset of the Orientation value in the file (for decoders that apply it themselves).
  std::size_t tiff_orientation_offset = 0;
};

// The metadata of a file of `format` ("jpeg", "png", "tiff", "webp"; others have none here).
// Throws Error(input) with `what` before the message when the orientation is not 1–8. A PNG's
// iCCP is compressed and comes from libpng instead (icc stays empty here).
PictureMetadata read_metadata(std::span<const std::uint8_t> bytes, const std::string& format,
                              const std::string& what);

// The orientation of a TIFF structure (an EXIF block's payload after "Exif\0\0", or a TIFF
// file): tag 274 of the first directory, 0 when absent or unreadable.
int tiff_orientation(std::span<const std::uint8_t> tiff, std::size_t* value_offset = nullptr);

// The picture as a viewer shows it: `stored` turned by EXIF orientation 1–8 (CIPA DC-008, 4.6.4:
// 2 mirror, 3 half turn, 4 flip, 5 transpose, 6 quarter turn clockwise, 7 transverse, 8 quarter
// turn counter-clockwise). Always a new buffer.
cv::Mat apply_orientation(const cv::Mat& stored, int orientation);

}  // namespace charanim::detail
