#include "charanim/io/image_io.hpp"

#include <jpeglib.h>
#include <png.h>
#include <webp/decode.h>
#include <zlib.h>

#include <cctype>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string_view>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/atomic_file.hpp"
#include "colour_profile.hpp"
#include "picture_metadata.hpp"
#include "readers.hpp"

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

// PNM (P1–P6): magic, then width and height as ASCII decimals separated by whitespace and
// '#' comments (Netpbm's format description).
std::optional<ImageHeader> probe_pnm(std::span<const std::uint8_t> b) {
  std::size_t pos = 2;
  std::int64_t values[2] = {0, 0};
  for (std::int64_t& value : values) {
    for (;;) {  // whitespace and comments
      if (pos >= b.size()) return std::nullopt;
      if (b[pos] == '#') {
        while (pos < b.size() && b[pos] != '\n' && b[pos] != '\r') ++pos;
      } else if (std::isspace(b[pos])) {
        ++pos;
      } else {
        break;
      }
    }
    if (!std::isdigit(b[pos])) return std::nullopt;
    while (pos < b.size() && std::isdigit(b[pos])) {
      value = std::min<std::int64_t>(value * 10 + (b[pos++] - '0'), INT32_MAX);
    }
  }
  return ImageHeader{"pnm", static_cast<int>(values[0]), static_cast<int>(values[1])};
}

// ---- PNG and JPEG are decoded with libpng and libjpeg directly rather than through OpenCV:
// both libraries report damage on stderr by default, and libjpeg carries on past corrupt data.
// Here every complaint becomes the message of an Error (one line, naming the file), and corrupt
// JPEG data is refused instead of decoded into grey blocks.

struct PngSource {
  std::span<const std::uint8_t> bytes;
  std::size_t pos = 0;
};

struct PngErrors {
  std::jmp_buf jump;
  char message[256] = "";
};

void png_read_bytes(png_structp png, png_bytep out, png_size_t n) {
  auto* source = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > source->bytes.size() - source->pos) png_error(png, "the data ends early");
  std::memcpy(out, source->bytes.data() + source->pos, n);
  source->pos += n;
}

[[noreturn]] void png_on_error(png_structp png, png_const_charp message) {
  auto* errors = static_cast<PngErrors*>(png_get_error_ptr(png));
  std::snprintf(errors->message, sizeof errors->message, "%s", message);
  std::longjmp(errors->jump, 1);
}

// Warnings are about ancillary chunks (colour profiles, text): the pixels are fine.
void png_on_warning(png_structp, png_const_charp) {}

struct PngReader {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngReader() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
};

// Decodes to 8-bit grey, grey + alpha, BGR or BGRA (palette expanded, tRNS → alpha, 16 → 8 bits
// by v/257 rounded, as OpenCV's decoder followed by to_8bit() did).
cv::Mat decode_png(std::span<const std::uint8_t> bytes, const std::string& what,
                   std::int64_t max_pixels, std::string& icc) {
  // Everything the error path touches lives on the heap or is set before setjmp (C11 7.13.2.1).
  const auto reader = std::make_unique<PngReader>();
  const auto errors = std::make_unique<PngErrors>();
  const auto image = std::make_unique<cv::Mat>();
  const auto rows = std::make_unique<std::vector<png_bytep>>();
  PngSource source{bytes};
  reader->png = png_create_read_struct(PNG_LIBPNG_VER_STRING, errors.get(), png_on_error, png_on_warning);
  if (!reader->png) throw Error(ErrorCode::internal, "libpng could not start");
  reader->info = png_create_info_struct(reader->png);
  if (!reader->info) throw Error(ErrorCode::internal, "libpng could not start");
  if (setjmp(errors->jump)) {
    throw Error(ErrorCode::input, what + "the PNG data is corrupt (" + errors->message + ")");
  }
  png_structp png = reader->png;
  png_infop info = reader->info;
  png_set_read_fn(png, &source, png_read_bytes);
  png_set_benign_errors(png, 1);
  png_set_user_limits(png, 0x7fffffff, 0x7fffffff);  // max_pixels decides
  png_read_info(png, info);
  png_uint_32 width = 0, height = 0;
  int depth = 0, colour = 0;
  png_get_IHDR(png, info, &width, &height, &depth, &colour, nullptr, nullptr, nullptr);
  if (std::int64_t{width} * height > max_pixels) png_error(png, "over the pixel limit");
  png_charp profile_name = nullptr;
  int compression = 0;
  png_bytep profile = nullptr;
  png_uint_32 profile_length = 0;
  if (png_get_iCCP(png, info, &profile_name, &compression, &profile, &profile_length) && profile) {
    icc.assign(reinterpret_cast<const char*>(profile), profile_length);
  }
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (depth == 16) png_set_scale_16(png);
  png_set_bgr(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const int channels = png_get_channels(png, info);
  if (channels < 1 || channels > 4 || png_get_rowbytes(png, info) != std::size_t{width} * channels) {
    png_error(png, "unexpected pixel layout");
  }
  image->create(static_cast<int>(height), static_cast<int>(width), CV_8UC(channels));
  rows->resize(height);
  for (png_uint_32 y = 0; y < height; ++y) (*rows)[y] = image->ptr(static_cast<int>(y));
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  return *image;
}

struct JpegErrors {
  jpeg_error_mgr manager;  // first: libjpeg sees a jpeg_error_mgr*
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = "";
  int warnings = 0;
  char first_warning[JMSG_LENGTH_MAX] = "";
};

[[noreturn]] void jpeg_on_error(j_common_ptr cinfo) {
  auto* errors = reinterpret_cast<JpegErrors*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, errors->message);
  std::longjmp(errors->jump, 1);
}

// Level −1 is a corrupt-data warning (libjpeg.txt, "Error handling"); others are trace output.
void jpeg_on_message(j_common_ptr cinfo, int level) {
  if (level >= 0) return;
  auto* errors = reinterpret_cast<JpegErrors*>(cinfo->err);
  if (errors->warnings++ == 0) (*cinfo->err->format_message)(cinfo, errors->first_warning);
}

// A progressive JPEG may hold any number of scans, each a pass over the whole coefficient
// buffer: thousands of tiny scans make a small file that takes minutes to decode. Real files
// have about ten (libjpeg-turbo's own fuzzers stop at 500).
constexpr int kMaxJpegScans = 500;

struct JpegProgress {
  jpeg_progress_mgr manager;  // first: libjpeg sees a jpeg_progress_mgr*
  JpegErrors* errors = nullptr;
};

void jpeg_on_progress(j_common_ptr cinfo) {
  if (!cinfo->is_decompressor) return;
  const auto* d = reinterpret_cast<j_decompress_ptr>(cinfo);
  if (d->input_scan_number > kMaxJpegScans) {
    auto* errors = reinterpret_cast<JpegProgress*>(cinfo->progress)->errors;
    std::snprintf(errors->message, sizeof errors->message, "more than %d progressive scans",
                  kMaxJpegScans);
    std::longjmp(errors->jump, 1);
  }
}

struct JpegReader {
  jpeg_decompress_struct cinfo{};
  bool created = false;
  ~JpegReader() {
    if (created) jpeg_destroy_decompress(&cinfo);
  }
};

// Decodes to 8-bit grey or BGR. CMYK and YCCK files (Adobe's inverted CMYK) are converted to BGR
// as OpenCV does: v = k − (255 − c)·k / 256.
cv::Mat decode_jpeg(std::span<const std::uint8_t> bytes, const std::string& what,
                    std::int64_t max_pixels) {
  const auto reader = std::make_unique<JpegReader>();
  const auto errors = std::make_unique<JpegErrors>();
  const auto progress = std::make_unique<JpegProgress>();
  const auto image = std::make_unique<cv::Mat>();
  const auto row = std::make_unique<std::vector<std::uint8_t>>();
  jpeg_decompress_struct* cinfo = &reader->cinfo;
  cinfo->err = jpeg_std_error(&errors->manager);
  errors->manager.error_exit = jpeg_on_error;
  errors->manager.emit_message = jpeg_on_message;
  progress->manager.progress_monitor = jpeg_on_progress;
  progress->errors = errors.get();
  if (setjmp(errors->jump)) {
    throw Error(ErrorCode::input, what + "the JPEG data is corrupt (" + errors->message + ")");
  }
  jpeg_create_decompress(cinfo);
  reader->created = true;
  cinfo->progress = &progress->manager;
  jpeg_mem_src(cinfo, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(cinfo, TRUE);
  if (std::int64_t{cinfo->image_width} * cinfo->image_height > max_pixels) {
    std::snprintf(errors->message, sizeof errors->message, "over the pixel limit");
    std::longjmp(errors->jump, 1);
  }
  const bool cmyk = cinfo->jpeg_color_space == JCS_CMYK || cinfo->jpeg_color_space == JCS_YCCK;
  const bool grey = cinfo->jpeg_color_space == JCS_GRAYSCALE;
  cinfo->out_color_space = cmyk ? JCS_CMYK : grey ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_start_decompress(cinfo);
  const int width = static_cast<int>(cinfo->output_width);
  const int height = static_cast<int>(cinfo->output_height);
  const int components = cinfo->output_components;
  if (components != (cmyk ? 4 : grey ? 1 : 3)) {
    std::snprintf(errors->message, sizeof errors->message, "unexpected colour layout");
    std::longjmp(errors->jump, 1);
  }
  image->create(height, width, grey ? CV_8UC1 : CV_8UC3);
  row->resize(static_cast<std::size_t>(width) * components);
  while (cinfo->output_scanline < cinfo->output_height) {
    const int y = static_cast<int>(cinfo->output_scanline);
    JSAMPROW out = cmyk ? row->data() : image->ptr(y);
    jpeg_read_scanlines(cinfo, &out, 1);
    if (cmyk) {
      const std::uint8_t* p = row->data();
      std::uint8_t* q = image->ptr(y);
      for (int x = 0; x < width; ++x, p += 4, q += 3) {
        const int k = p[3];
        q[2] = static_cast<std::uint8_t>(k - (((255 - p[0]) * k) >> 8));
        q[1] = static_cast<std::uint8_t>(k - (((255 - p[1]) * k) >> 8));
        q[0] = static_cast<std::uint8_t>(k - (((255 - p[2]) * k) >> 8));
      }
    }
  }
  jpeg_finish_decompress(cinfo);
  if (errors->warnings > 0) {
    throw Error(ErrorCode::input, what + "the JPEG data is corrupt (" + errors->first_warning + ")");
  }
  return *image;
}

// BMP, TIFF, WebP and PNM through cv::imdecode. OpenCV 4.6 reports a decoder's exception on
// std::cerr ("imdecode_(''): can't read data: …") and then returns an empty Mat, which becomes the
// one Error line here; so std::cerr is muted while OpenCV decodes. One decode at a time: what
// other threads send to std::cerr meanwhile is lost (charanim's own messages use C stdio or come
// after the work).
cv::Mat decode_with_opencv(std::span<const std::uint8_t> bytes, const std::string& what) {
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  struct MuteCerr {
    std::streambuf* saved = std::cerr.rdbuf(nullptr);
    ~MuteCerr() {
      std::cerr.rdbuf(saved);
      std::cerr.clear();
    }
  } mute;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8U, const_cast<std::uint8_t*>(bytes.data()));
    return cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::input, what + "the decoder failed (" + e.err + ")");
  }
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

// Grey, grey + alpha, BGR or BGRA (8-bit) as an Image.
Image split_channels(const cv::Mat& m, const std::string& what) {
  Image image;
  switch (m.channels()) {
    case 1:
      cv::cvtColor(m, image.bgr, cv::COLOR_GRAY2BGR);
      break;
    case 2: {  // grey + alpha
      cv::Mat planes[2];
      cv::split(m, planes);
      cv::cvtColor(planes[0], image.bgr, cv::COLOR_GRAY2BGR);
      image.alpha = planes[1];
      break;
    }
    case 3:
      image.bgr = m.clone();
      break;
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

// A TIFF with an orientation other than 1, its Orientation value set to 1 in a copy: OpenCV's
// TIFF decoder applies the flips of some orientations itself, the turns of none; the pixels are
// turned here for every format alike.
std::vector<std::uint8_t> tiff_as_stored(std::span<const std::uint8_t> b,
                                         std::size_t value_offset) {
  std::vector<std::uint8_t> copy(b.begin(), b.end());
  const bool little = copy[0] == 'I';
  copy[value_offset] = little ? 1 : 0;
  copy[value_offset + 1] = little ? 0 : 1;
  return copy;
}

struct Decoded {
  cv::Mat pixels;                    // as decoded: 8 or 16 bits, 1–4 channels, as stored
  detail::PictureMetadata metadata;  // orientation still to apply, profile still to convert
};

// The pixels and what the file says about them, each format through its decoder.
Decoded decode_pixels(std::span<const std::uint8_t> bytes, const ImageHeader& header,
                      const std::string& what, std::int64_t max_pixels) {
  Decoded d;
  if (header.format == "heif" || header.format == "avif") {
    detail::HeifPicture heif = detail::decode_heif(bytes, what, max_pixels);
    d.pixels = std::move(heif.pixels);
    d.metadata.icc = std::move(heif.icc);
    return d;
  }
  d.metadata = detail::read_metadata(bytes, header.format, what);
  if (header.format == "png") {
    if (std::optional<std::string> problem = png_structure_problem(bytes)) {
      throw Error(ErrorCode::input, what + *problem);
    }
    d.pixels = decode_png(bytes, what, max_pixels, d.metadata.icc);
  } else if (header.format == "jpeg") {
    if (!jpeg_has_end_marker(bytes))
      throw Error(ErrorCode::input, what + "the JPEG data is truncated");
    d.pixels = decode_jpeg(bytes, what, max_pixels);
  } else if (header.format == "gif") {
    d.pixels = detail::decode_gif(bytes, what, max_pixels);
  } else {
    if (bytes.size() > static_cast<std::size_t>(INT32_MAX)) {
      throw Error(ErrorCode::input, what + "the file is over 2 GiB");
    }
    if (header.format == "tiff" && d.metadata.orientation != 1) {
      d.pixels =
          decode_with_opencv(tiff_as_stored(bytes, d.metadata.tiff_orientation_offset), what);
    } else {
      d.pixels = decode_with_opencv(bytes, what);
    }
  }
  return d;
}

}  // namespace

namespace {

// The header's size as the pixels are stored (HEIF: after irot).
std::optional<ImageHeader> probe_as_stored(std::span<const std::uint8_t> b) {
  if (starts_with(b, {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A})) {
    if (b.size() < 24) return std::nullopt;
    return ImageHeader{"png", static_cast<int>(std::min<std::uint32_t>(be32(&b[16]), INT32_MAX)),
                       static_cast<int>(std::min<std::uint32_t>(be32(&b[20]), INT32_MAX))};
  }
  if (starts_with(b, {0xFF, 0xD8})) return probe_jpeg(b);
  if (detail::looks_like_heif(b)) return detail::probe_heif(b);
  if (starts_with(b, {'B', 'M'}) && b.size() >= 26) {
    const std::uint32_t dib = le32(&b[14]);
    if (dib == 12) return ImageHeader{"bmp", static_cast<int>(le16(&b[18])),
                                      static_cast<int>(le16(&b[20]))};
    // Signed: a negative height means top-down rows. |INT32_MIN| does not fit an int: clamp.
    const std::int64_t w = static_cast<std::int32_t>(le32(&b[18]));
    const std::int64_t h = static_cast<std::int32_t>(le32(&b[22]));
    const auto size = [](std::int64_t v) { return static_cast<int>(std::min<std::int64_t>(v < 0 ? -v : v, INT32_MAX)); };
    return ImageHeader{"bmp", size(w), size(h)};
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
  if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6' && std::isspace(b[2])) {
    return probe_pnm(b);
  }
  return std::nullopt;
}

}  // namespace

std::optional<ImageHeader> probe_header(std::span<const std::uint8_t> b) {
  std::optional<ImageHeader> header = probe_as_stored(b);
  if (!header) return header;
  try {
    header->orientation = detail::read_metadata(b, header->format, "").orientation;
  } catch (const Error&) {
    return header;  // an orientation outside 1–8: the real read says so
  }
  if (header->orientation >= 5) std::swap(header->width, header->height);  // a quarter turn
  return header;
}

Image decode_image(std::span<const std::uint8_t> bytes, const std::string& name,
                   const ReadOptions& options) {
  ensure_valid(options);
  const std::string what = "cannot read '" + name + "': ";
  if (bytes.empty()) throw Error(ErrorCode::input, what + "the file is empty");

  // Only the formats whose header is probed here are decoded, so that every picture passes the
  // pixel limit before a decoder allocates anything (and OpenCV's other decoders — OpenEXR,
  // Radiance HDR, JPEG 2000, … — are not exposed to arbitrary files).
  const std::optional<ImageHeader> header = probe_header(bytes);
  if (!header && detail::looks_like_heif(bytes)) {
    (void)detail::decode_heif(bytes, what, options.max_pixels);  // throws libheif's reason
    throw Error(ErrorCode::input, what + "the HEIF header is truncated or corrupt");
  }
  if (!header) {
    if (starts_with(bytes, {0x89, 'P', 'N', 'G'})) throw Error(ErrorCode::input, what + "the PNG data is truncated");
    if (starts_with(bytes, {0xFF, 0xD8})) {
      throw Error(ErrorCode::input, what + "the JPEG data is corrupt (no frame header before the image data)");
    }
    // Known signatures whose header could not be read: say which format is damaged.
    static constexpr std::pair<std::string_view, const char*> kSignatures[] = {
        {{"II*\0", 4}, "TIFF"}, {{"MM\0*", 4}, "TIFF"}, {"BM", "BMP"}, {"RIFF", "WebP"}, {"GIF8", "GIF"}};
    for (const auto& [signature, format] : kSignatures) {
      if (bytes.size() >= signature.size() &&
          std::memcmp(bytes.data(), signature.data(), signature.size()) == 0) {
        throw Error(ErrorCode::input, what + "the " + format + " header is truncated or corrupt");
      }
    }
    throw Error(ErrorCode::input, what +
                                      "not a picture in a format charanim reads (PNG, JPEG, BMP, "
                                      "TIFF, WebP, PNM, GIF, HEIC, AVIF)");
  }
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
  Decoded decoded = decode_pixels(bytes, *header, what, options.max_pixels);
  if (decoded.pixels.empty()) {
    throw Error(ErrorCode::input, what + "the " + header->format + " data is truncated or corrupt");
  }
  if (std::int64_t{decoded.pixels.cols} * decoded.pixels.rows > options.max_pixels) {
    throw Error(ErrorCode::input, what + "over the limit of " + megapixels(options.max_pixels) +
                                      " (--max-pixels)");
  }
  Image image = split_channels(to_8bit(decoded.pixels), what);
  image.orientation = decoded.metadata.orientation;
  detail::convert_to_srgb(image.bgr, decoded.metadata.icc, what);
  if (decoded.metadata.orientation != 1) {
    image.bgr = detail::apply_orientation(image.bgr, decoded.metadata.orientation);
    if (image.has_alpha())
      image.alpha = detail::apply_orientation(image.alpha, decoded.metadata.orientation);
  }
  return image;
}

std::optional<ImageHeader> read_header(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes(1 << 20);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return probe_header(bytes);
}

Image read_image(const fs::path& path, const ReadOptions& options) {
  ensure_valid(options);
  const std::string name = path.string();
  const std::string what = "cannot read '" + name + "': ";
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error(ErrorCode::input, what + "no such file");
  if (fs::is_directory(status)) throw Error(ErrorCode::input, what + "it is a folder, not a picture");
  // A device or a pipe (/dev/zero, a FIFO) would be read forever or block.
  if (!fs::is_regular_file(status)) throw Error(ErrorCode::input, what + "not a regular file");
  // No picture within the pixel limit needs more bytes than this: 16 per pixel covers 16-bit RGBA
  // stored raw twice over, plus 64 MiB of metadata. Anything bigger is refused before reading.
  const std::uintmax_t size = fs::file_size(path, ec);
  const std::uintmax_t limit = static_cast<std::uintmax_t>(options.max_pixels) * 16 + (64u << 20);
  if (!ec && size > limit) {
    throw Error(ErrorCode::input, what + "the file is " + std::to_string(size >> 20) +
                                      " MiB, more than a picture within the pixel limit needs (--max-pixels)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::input, what + "permission denied");
  std::vector<std::uint8_t> bytes(ec ? 0 : static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return decode_image(bytes, name, options);
}

void write_png(const AtomicFile& file, const cv::Mat& image) {
  CHARANIM_ASSERT(image.depth() == CV_8U);
  // Encoded in memory and written with checked writes: cv::imwrite does not notice a write that
  // fails when its buffered file is closed (a full disk), and would leave a short PNG.
  std::vector<std::uint8_t> png;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, 6});
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::internal, "PNG encoding of '" + file.target().string() + "' failed: " + e.err);
  }
  if (!ok) throw Error(ErrorCode::internal, "PNG encoding of '" + file.target().string() + "' failed");
  file.write(std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

void write_png(const fs::path& path, const cv::Mat& image) {
  AtomicFile file(path);
  write_png(file, image);
  file.commit();
}

}  // namespace charanim
