#pragma once
// Reading pictures. PNG, JPEG (incl. CMYK), BMP, TIFF, WebP, PNM, single-frame GIF and HEIC /
// HEIF / AVIF at 8 or 16 bits (HEIF's higher depths reduced to 8), grey, grey + alpha, palette,
// BGR or BGRA, are normalised to an Image (8-bit BGR + optional alpha) as a viewer shows them:
// turned upright by their EXIF orientation (HEIF: irot / imir) and converted from their embedded
// ICC profile to sRGB (none: sRGB assumed). Other formats are refused, so that every picture's
// pixel count is checked against a limit from its header before anything is decoded (a
// decompression bomb is refused cheaply). PNG and JPEG go through libpng and libjpeg directly so
// that damage is an Error, never output on stderr; corrupt JPEG data is refused rather than
// decoded into grey blocks. An animated GIF, an orientation outside 1–8 and a profile Little CMS
// cannot read are refused too.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

#include "charanim/core/image.hpp"
#include "charanim/io/atomic_file.hpp"

namespace charanim {

struct ReadOptions {
  std::int64_t max_pixels = 64'000'000;  // refuse pictures with more pixels than this (64 MP)
  std::optional<std::string> validate() const;
};

// What a file's header says, without decoding the pixels.
struct ImageHeader {
  std::string format;  // "png", "jpeg", "bmp", "gif", "webp", "tiff", "pnm", "heif", "avif"
  int width = 0;        // upright: after the EXIF orientation (HEIF: irot)
  int height = 0;
  int orientation = 1;  // the EXIF orientation found (1 when none or not one of 1–8)
};

// Reads the header of an in-memory file. nullopt when the bytes are not a format this function
// knows (OpenCV may still decode it; its own limit applies then).
std::optional<ImageHeader> probe_header(std::span<const std::uint8_t> bytes);

// The header of a picture file (from its first MiB), or nullopt when it cannot be read or is
// not a format probe_header() knows. For cheap checks before the real read (which reports).
std::optional<ImageHeader> read_header(const std::filesystem::path& path);

// Reads and normalises a picture. Throws Error(input) naming the file and the problem; only
// regular files are read (not devices or pipes), and no file bigger than a picture within the
// pixel limit can be (16 bytes per pixel + 64 MiB).
Image read_image(const std::filesystem::path& path, const ReadOptions& options = {});

// Decodes an in-memory file; `name` is used in messages.
Image decode_image(std::span<const std::uint8_t> bytes, const std::string& name,
                   const ReadOptions& options = {});

// Writes an 8-bit picture (1, 3 or 4 channels) as PNG, atomically. Throws Error(input) when the
// folder is missing or not writable.
void write_png(const std::filesystem::path& path, const cv::Mat& image);

// Writes the PNG into `file`'s temporary file without committing it (for several outputs that
// appear together or not at all). Throws Error(input).
void write_png(const AtomicFile& file, const cv::Mat& image);

}  // namespace charanim
