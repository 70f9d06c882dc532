#include "charanim/io/image_io.hpp"

#include <webp/decode.h>
#include <zlib.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/atomic_file.hpp"

namespace charanim {
namespace fs = std::filesystem;

std::optional<std::string> ReadOptions::validate() const {
  return check_range<std::int64_t>("max_pixels", max_pixels, 1, std::int64_t{1} << 40);
}

namespace {

std::uint32_t be16(const std::uint8_t* p) { return (std::uint32_t{p[0]} << 8) | p[1]; }
std::uint32_t be32(const std::uint8_t* p) { return (be16(p) << 16) | be16(p + 2); }
std::uint32_t le16(const std::uint8_t* p) { return (std::uint32_t{p[1]} << 8) | p[0]; }
std::uint32_t le32(const std::uint8_t* p) { return (le16(p + 2) << 16) | le16(p); }

bool starts_with(std::span<const std::uint8_t> b, std::initializer_list<std::uint8_t> sig) {
  if (b.size() < sig.size()) return false;
  std::size_t i = 0;
  for (std::uint8_t s : sig)
    if (b[i++] != s) return false;
  return true;
}

// JPEG: walk the marker segments to the first start-of-frame (ITU T.81, B.2).
std::optional<ImageHeader> probe_jpeg(std::span<const std::uint8_t> b) {
  std::size_t pos = 2;
  while (pos + 4 <= b.size()) {
    if (b[pos] != 0xFF) return std::nullopt;
    std::uint8_t marker = b[pos + 1];
    if (marker == 0xFF) {  // fill byte
      ++pos;
      continue;
    }
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {
      pos += 2;
      continue;
    }
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // no frame header before scan
    const std::size_t length = be16(&b[pos + 2]);
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                     marker != 0xCC;
    if (sof) {
      if (pos + 9 > b.size()) return std::nullopt;
      return ImageHeader{"jpeg", static_cast<int>(be16(&b[pos + 7])),
                         static_cast<int>(be16(&b[pos + 5]))};
    }
    pos += 2 + length;
  }
  return std::nullopt;
}

// TIFF: the first image file directory's ImageWidth (256) and ImageLength (257) tags.
std::optional<ImageHeader> probe_tiff(std::span<const std::uint8_t> b) {
  const bool little = b[0] == 'I';
  auto u16 = [&](std::size_t o) { return little ? le16(&b[o]) : be16(&b[o]); };
  auto u32 = [&](std::size_t o) { return little ? le32(&b[o]) : be32(&b[o]); };
  const std::size_t ifd = u32(4);
  if (ifd + 2 > b.size()) return std::nullopt;
  const std::size_t count = u16(ifd);
  std::int64_t width = -1, height = -1;
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t e = ifd + 2 + 12 * i;
    if (e + 12 > b.size()) return std::nullopt;
    const std::uint32_t tag = u16(e), type = u16(e + 2);
    const std::int64_t value = type == 3 ? u16(e + 8) : u32(e + 8);
    if (tag == 256) width = value;
    if (tag == 257) height = value;
  }
  if (width < 0 || height < 0) return std::nullopt;
  return ImageHeader{"tiff", static_cast<int>(std::min<std::int64_t>(width, INT32_MAX)),
                     static_cast<int>(std::min<std::int64_t>(height, INT32_MAX))};
}

// A JPEG whose end-of-image marker is missing was cut short; libjpeg would pad it with grey.
bool jpeg_has_end_marker(std::span<const std::uint8_t> b) {
  const std::size_t window = std::min<std::size_t>(b.size(), 1 << 16);
  for (std::size_t i = b.size() - 1; i + window >= b.size() && i >= 1; --i) {
    if (b[i - 1] == 0xFF && b[i] == 0xD9) return true;
  }
  return false;
}

// PNG: walks the chunks (length, type, data, CRC) to IEND, checking each CRC. libpng would
// report a cut or damaged file on stderr while decoding; this answers first, and quietly.
std::optional<std::string> png_structure_problem(std::span<const std::uint8_t> b) {
  std::size_t pos = 8;
  while (pos + 12 <= b.size()) {
    const std::size_t length = be32(&b[pos]);
    if (length > b.size() - pos - 12) return std::string("the PNG data is truncated");
    const std::uint8_t* type = &b[pos + 4];
    const uLong crc = crc32(crc32(0L, Z_NULL, 0), type, static_cast<uInt>(length + 4));
    if (crc != be32(&b[pos + 8 + length])) {
      return "the PNG data is corrupt (bad CRC in chunk '" +
             std::string(reinterpret_cast<const char*>(type), 4) + "')";
    }
    if (std::memcmp(type, "IEND", 4) == 0) return std::nullopt;
    pos += 12 + length;
  }
  return std::string("the PNG data is truncated");
}

std::string megapixels(std::int64_t pixels) {
  std::ostringstream s;
  s.precision(3);
  s << static_cast<double>(pixels) / 1e6 << " MP";
  return s.str();
}

cv::Mat to_8bit(const cv::Mat& m) {
  if (m.depth() == CV_8U) return m;
  cv::Mat out;
  switch (m.depth()) {
    case CV_16U: m.convertTo(out, CV_8U, 1.0 / 257.0); break;
    case CV_32F:
    case CV_64F: m.convertTo(out, CV_8U, 255.0); break;
    default: m.convertTo(out, CV_8U); break;
  }
  return out;
}

}  // namespace

std::optional<ImageHeader> probe_header(std::span<const std::uint8_t> b) {
  if (starts_with(b, {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A})) {
    if (b.size() < 24) return std::nullopt;
    return ImageHeader{"png", static_cast<int>(std::min<std::uint32_t>(be32(&b[16]), INT32_MAX)),
                       static_cast<int>(std::min<std::uint32_t>(be32(&b[20]), INT32_MAX))};
  }
  if (starts_with(b, {0xFF, 0xD8})) return probe_jpeg(b);
  if (starts_with(b, {'B', 'M'}) && b.size() >= 26) {
    const std::uint32_t dib = le32(&b[14]);
    if (dib == 12) return ImageHeader{"bmp", static_cast<int>(le16(&b[18])),
                                      static_cast<int>(le16(&b[20]))};
    const auto w = static_cast<std::int32_t>(le32(&b[18]));
    const auto h = static_cast<std::int32_t>(le32(&b[22]));
    return ImageHeader{"bmp", w < 0 ? -w : w, h < 0 ? -h : h};
  }
  if ((starts_with(b, {'G', 'I', 'F', '8', '7', 'a'}) ||
       starts_with(b, {'G', 'I', 'F', '8', '9', 'a'})) &&
      b.size() >= 10) {
    return ImageHeader{"gif", static_cast<int>(le16(&b[6])), static_cast<int>(le16(&b[8]))};
  }
  if (starts_with(b, {'R', 'I', 'F', 'F'}) && b.size() >= 16 && b[8] == 'W' && b[9] == 'E' &&
      b[10] == 'B' && b[11] == 'P') {
    int w = 0, h = 0;
    if (!WebPGetInfo(b.data(), b.size(), &w, &h)) return std::nullopt;
    return ImageHeader{"webp", w, h};
  }
  if ((starts_with(b, {'I', 'I', 42, 0}) || starts_with(b, {'M', 'M', 0, 42})) && b.size() >= 8) {
    return probe_tiff(b);
  }
  return std::nullopt;
}

Image decode_image(std::span<const std::uint8_t> bytes, const std::string& name,
                   const ReadOptions& options) {
  ensure_valid(options);
  const std::string what = "cannot read '" + name + "': ";
  if (bytes.empty()) throw Error(ErrorCode::input, what + "the file is empty");

  const std::optional<ImageHeader> header = probe_header(bytes);
  if (header) {
    const std::int64_t pixels = std::int64_t{header->width} * header->height;
    if (header->width <= 0 || header->height <= 0) {
      throw Error(ErrorCode::input, what + "its " + header->format + " header is invalid");
    }
    if (pixels > options.max_pixels) {
      throw Error(ErrorCode::input,
                  what + std::to_string(header->width) + "x" + std::to_string(header->height) +
                      " pixels (" + megapixels(pixels) + ") is over the limit of " +
                      megapixels(options.max_pixels) + " (--max-pixels)");
    }
    if (header->format == "gif") {
      throw Error(ErrorCode::input, what + "GIF input is not supported; convert it to PNG");
    }
    if (header->format == "png") {
      if (std::optional<std::string> problem = png_structure_problem(bytes)) {
        throw Error(ErrorCode::input, what + *problem);
      }
    }
    if (header->format == "jpeg" && !jpeg_has_end_marker(bytes)) {
      throw Error(ErrorCode::input, what + "the JPEG data is truncated");
    }
  }

  cv::Mat decoded;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8U,
                         const_cast<std::uint8_t*>(bytes.data()));
    decoded = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::input, what + "the decoder failed (" + e.err + ")");
  }
  if (decoded.empty()) {
    throw Error(ErrorCode::input,
                what + (header ? "the " + header->format + " data is truncated or corrupt"
                               : std::string("not a picture in a format charanim reads")));
  }
  if (std::int64_t{decoded.cols} * decoded.rows > options.max_pixels) {
    throw Error(ErrorCode::input, what + "over the limit of " + megapixels(options.max_pixels) +
                                      " (--max-pixels)");
  }

  cv::Mat m = to_8bit(decoded);
  Image image;
  switch (m.channels()) {
    case 1: cv::cvtColor(m, image.bgr, cv::COLOR_GRAY2BGR); break;
    case 2: {  // grey + alpha
      cv::Mat planes[2];
      cv::split(m, planes);
      cv::cvtColor(planes[0], image.bgr, cv::COLOR_GRAY2BGR);
      image.alpha = planes[1];
      break;
    }
    case 3: image.bgr = m.clone(); break;
    case 4: {
      cv::cvtColor(m, image.bgr, cv::COLOR_BGRA2BGR);
      cv::extractChannel(m, image.alpha, 3);
      break;
    }
    default:
      throw Error(ErrorCode::input, what + std::to_string(m.channels()) + " channels per pixel");
  }
  return image;
}

Image read_image(const fs::path& path, const ReadOptions& options) {
  const std::string name = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(ErrorCode::input, "cannot read '" + name + "': no such file");
  if (fs::is_directory(path, ec)) {
    throw Error(ErrorCode::input, "cannot read '" + name + "': it is a folder, not a picture");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::input, "cannot read '" + name + "': permission denied");
  // The header is checked before the whole file is loaded only as far as the pixel limit goes;
  // compressed sizes are small next to decoded ones, so reading the bytes is cheap.
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  return decode_image(bytes, name, options);
}

void write_png(const fs::path& path, const cv::Mat& image) {
  CHARANIM_ASSERT(image.depth() == CV_8U);
  AtomicFile file(path);
  bool ok = false;
  try {
    ok = cv::imwrite(file.temp_path().string(), image, {cv::IMWRITE_PNG_COMPRESSION, 6});
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::input, "cannot write '" + path.string() + "': " + e.err);
  }
  if (!ok) throw Error(ErrorCode::input, "cannot write '" + path.string() + "': encoder failed");
  file.commit();
}

}  // namespace charanim
