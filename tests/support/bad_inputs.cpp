#include "support/bad_inputs.hpp"

#include <gif_lib.h>
#include <jpeglib.h>
#include <libheif/heif.h>
#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace charanim::test {
namespace fs = std::filesystem;

namespace {

std::string to_string(const std::vector<std::uint8_t>& v) { return std::string(v.begin(), v.end()); }

std::uint32_t read_be32(const std::string& s, std::size_t pos) {
  return (std::uint32_t{static_cast<std::uint8_t>(s[pos])} << 24) |
         (std::uint32_t{static_cast<std::uint8_t>(s[pos + 1])} << 16) |
         (std::uint32_t{static_cast<std::uint8_t>(s[pos + 2])} << 8) |
         std::uint32_t{static_cast<std::uint8_t>(s[pos + 3])};
}

void put_be32(std::string& s, std::size_t pos, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[pos + static_cast<std::size_t>(i)] = static_cast<char>(v >> (24 - 8 * i));
}

void put_be16(std::string& s, std::size_t pos, std::uint32_t v) {
  s[pos] = static_cast<char>(v >> 8);
  s[pos + 1] = static_cast<char>(v);
}

// One PNG chunk: length, type, data, CRC of type + data.
std::string png_chunk(const std::string& type, const std::string& data) {
  std::string c(4, '\0');
  put_be32(c, 0, static_cast<std::uint32_t>(data.size()));
  c += type + data;
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, reinterpret_cast<const Bytef*>(c.data() + 4), static_cast<uInt>(type.size() + data.size()));
  std::string tail(4, '\0');
  put_be32(tail, 0, static_cast<std::uint32_t>(crc));
  return c + tail;
}

// Offset of the first chunk of `type` in a PNG (its length field), or npos.
std::size_t find_png_chunk(const std::string& png, const std::string& type) {
  std::size_t pos = 8;
  while (pos + 12 <= png.size()) {
    if (png.compare(pos + 4, 4, type) == 0) return pos;
    pos += 12 + read_be32(png, pos);
  }
  return std::string::npos;
}

// Offset of the first start-of-frame segment's marker in a JPEG (FF C0–C2), or npos.
std::size_t find_jpeg_sof(const std::string& jpeg) {
  std::size_t pos = 2;
  while (pos + 4 <= jpeg.size()) {
    const auto marker = static_cast<std::uint8_t>(jpeg[pos + 1]);
    if (marker >= 0xC0 && marker <= 0xC2) return pos;
    const std::size_t length = (static_cast<std::uint8_t>(jpeg[pos + 2]) << 8) |
                               static_cast<std::uint8_t>(jpeg[pos + 3]);
    pos += 2 + length;
  }
  return std::string::npos;
}

// Offset just after the start-of-scan header (the first entropy-coded byte), or npos.
std::size_t find_jpeg_scan_data(const std::string& jpeg) {
  std::size_t pos = 2;
  while (pos + 4 <= jpeg.size()) {
    const auto marker = static_cast<std::uint8_t>(jpeg[pos + 1]);
    const std::size_t length = (static_cast<std::uint8_t>(jpeg[pos + 2]) << 8) |
                               static_cast<std::uint8_t>(jpeg[pos + 3]);
    if (marker == 0xDA) return pos + 2 + length;
    pos += 2 + length;
  }
  return std::string::npos;
}

std::string random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(byte(rng));
  return s;
}

// Palette index of a colour in the 6×6×6 cube (0–215), and the cube's colours.
int cube_index(const cv::Vec3b& bgr) {
  const auto level = [](int v) { return (v * 5 + 127) / 255; };
  return level(bgr[2]) * 36 + level(bgr[1]) * 6 + level(bgr[0]);
}
cv::Vec3b cube_rgb(int i) {
  return cv::Vec3b(static_cast<uchar>(51 * (i / 36)), static_cast<uchar>(51 * (i / 6 % 6)),
                   static_cast<uchar>(51 * (i % 6)));  // r, g, b
}

// libpng writing into a std::string.
void png_write_string(png_structp png, png_bytep data, png_size_t n) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), n);
}
void png_flush_nothing(png_structp) {}
[[noreturn]] void png_fail(png_structp, png_const_charp message) {
  throw std::runtime_error(std::string("libpng: ") + message);
}

// Writes rows of `channels` interleaved 8-bit values with libpng.
std::string write_png_rows(int width, int height, int colour_type,
                           const std::vector<std::vector<std::uint8_t>>& rows,
                           const std::vector<png_color>& palette = {}) {
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, png_fail, nullptr);
  png_infop info = png_create_info_struct(png);
  try {
    png_set_write_fn(png, &out, png_write_string, png_flush_nothing);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
                 colour_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (!palette.empty()) png_set_PLTE(png, info, palette.data(), static_cast<int>(palette.size()));
    png_write_info(png, info);
    for (const auto& row : rows) png_write_row(png, row.data());
    png_write_end(png, nullptr);
  } catch (...) {
    png_destroy_write_struct(&png, &info);
    throw;
  }
  png_destroy_write_struct(&png, &info);
  return out;
}

struct JpegFail {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
};
[[noreturn]] void jpeg_fail(j_common_ptr cinfo) { std::longjmp(reinterpret_cast<JpegFail*>(cinfo->err)->jump, 1); }

// GIF output into a std::string.
int gif_write_string(GifFileType* gif, const GifByteType* data, int n) {
  static_cast<std::string*>(gif->UserData)->append(reinterpret_cast<const char*>(data), static_cast<std::size_t>(n));
  return n;
}

cv::Mat small_character() {
  cv::Mat bgr, mask;
  draw_character(kSmallSize, bgr, mask);
  return bgr;
}

cv::Mat small_mask() {
  cv::Mat bgr, mask;
  draw_character(kSmallSize, bgr, mask);
  return mask;
}

}  // namespace

void draw_character(cv::Size size, cv::Mat& bgr, cv::Mat& mask) {
  bgr.create(size, CV_8UC3);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> noise(-18, 18);
  // Background: a soft green-to-grey gradient with texture.
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const int g = 120 + 60 * x / size.width;
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(90 + noise(rng)),
                                          cv::saturate_cast<uchar>(g + noise(rng)),
                                          cv::saturate_cast<uchar>(100 + noise(rng)));
    }
  }
  mask = cv::Mat::zeros(size, CV_8UC1);
  const cv::Point centre(size.width / 2, size.height / 2);
  const int u = std::min(size.width, size.height) / 14;
  // Body, head, a raised arm and a nose pointing left (asymmetric).
  cv::ellipse(mask, centre + cv::Point(0, 2 * u), cv::Size(2 * u, 3 * u), 0, 0, 360, 255, cv::FILLED);
  cv::circle(mask, centre + cv::Point(0, -2 * u), static_cast<int>(1.6 * u), 255, cv::FILLED);
  cv::ellipse(mask, centre + cv::Point(2 * u, 0), cv::Size(u / 2, 2 * u), -35, 0, 360, 255, cv::FILLED);
  cv::ellipse(mask, centre + cv::Point(-2 * u, -2 * u), cv::Size(u, u / 3), 0, 0, 360, 255, cv::FILLED);
  cv::Mat character(size, CV_8UC3, cv::Scalar(40, 40, 200));  // red
  cv::circle(character, centre + cv::Point(0, -2 * u), static_cast<int>(1.6 * u), cv::Scalar(140, 200, 250), cv::FILLED);
  cv::circle(character, centre + cv::Point(-u / 2, -2 * u - u / 3), u / 4, cv::Scalar(30, 30, 30), cv::FILLED);
  character.copyTo(bgr, mask);
}

std::string encode_png(const cv::Mat& image) {
  std::vector<std::uint8_t> buf;
  if (!cv::imencode(".png", image, buf)) throw std::runtime_error("PNG encoding failed");
  return to_string(buf);
}

std::string encode_jpeg(const cv::Mat& image, int quality) {
  std::vector<std::uint8_t> buf;
  if (!cv::imencode(".jpg", image, buf, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw std::runtime_error("JPEG encoding failed");
  }
  return to_string(buf);
}

std::string encode_png_palette(const cv::Mat& bgr) {
  std::vector<png_color> palette(216);
  for (int i = 0; i < 216; ++i) {
    const cv::Vec3b c = cube_rgb(i);
    palette[static_cast<std::size_t>(i)] = png_color{c[0], c[1], c[2]};
  }
  std::vector<std::vector<std::uint8_t>> rows(static_cast<std::size_t>(bgr.rows));
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      rows[static_cast<std::size_t>(y)].push_back(static_cast<std::uint8_t>(cube_index(bgr.at<cv::Vec3b>(y, x))));
    }
  }
  return write_png_rows(bgr.cols, bgr.rows, PNG_COLOR_TYPE_PALETTE, rows, palette);
}

std::string encode_png_grey_alpha(const cv::Mat& grey, const cv::Mat& alpha) {
  std::vector<std::vector<std::uint8_t>> rows(static_cast<std::size_t>(grey.rows));
  for (int y = 0; y < grey.rows; ++y) {
    for (int x = 0; x < grey.cols; ++x) {
      rows[static_cast<std::size_t>(y)].push_back(grey.at<uchar>(y, x));
      rows[static_cast<std::size_t>(y)].push_back(alpha.at<uchar>(y, x));
    }
  }
  return write_png_rows(grey.cols, grey.rows, PNG_COLOR_TYPE_GRAY_ALPHA, rows);
}

namespace {

// JPEG at quality 95 through libjpeg from rows `stride` bytes apart: `components` samples a pixel
// in `space`; `full_chroma` keeps every chroma sample (4:4:4) instead of libjpeg's default.
std::string libjpeg_encode(const unsigned char* pixels, std::size_t stride, cv::Size size,
                           int components, J_COLOR_SPACE space, bool full_chroma) {
  jpeg_compress_struct cinfo{};
  JpegFail fail{};
  unsigned char* buffer = nullptr;
  unsigned long bytes = 0;
  cinfo.err = jpeg_std_error(&fail.manager);
  fail.manager.error_exit = jpeg_fail;
  if (setjmp(fail.jump)) {
    jpeg_destroy_compress(&cinfo);
    std::free(buffer);
    throw std::runtime_error("JPEG encoding failed");
  }
  jpeg_create_compress(&cinfo);
  jpeg_mem_dest(&cinfo, &buffer, &bytes);
  cinfo.image_width = static_cast<JDIMENSION>(size.width);
  cinfo.image_height = static_cast<JDIMENSION>(size.height);
  cinfo.input_components = components;
  cinfo.in_color_space = space;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, 95, TRUE);
  if (full_chroma) {
    for (int i = 0; i < components; ++i)
      cinfo.comp_info[i].h_samp_factor = cinfo.comp_info[i].v_samp_factor = 1;
  }
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(pixels + cinfo.next_scanline * stride);
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  std::string out(reinterpret_cast<const char*>(buffer), bytes);
  std::free(buffer);
  return out;
}

}  // namespace

std::string encode_jpeg_cmyk(const cv::Mat& bgr) {
  // Adobe CMYK JPEGs store inverted ink values: k' = max(r, g, b), c' = r·255/k' (and so on),
  // which decoders turn back into r = k' − (255 − c')·k'/256 ≈ c'·k'/255.
  std::vector<std::uint8_t> cmyk(static_cast<std::size_t>(bgr.total()) * 4);
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      const int k = std::max({p[0], p[1], p[2]});
      std::uint8_t* q = &cmyk[(static_cast<std::size_t>(y) * bgr.cols + x) * 4];
      q[0] = static_cast<std::uint8_t>(k ? p[2] * 255 / k : 0);
      q[1] = static_cast<std::uint8_t>(k ? p[1] * 255 / k : 0);
      q[2] = static_cast<std::uint8_t>(k ? p[0] * 255 / k : 0);
      q[3] = static_cast<std::uint8_t>(k);
    }
  }
  return libjpeg_encode(cmyk.data(), static_cast<std::size_t>(bgr.cols) * 4, bgr.size(), 4,
                        JCS_CMYK,
                        false);  // CMYK in → CMYK in the file, with an Adobe marker
}

std::string encode_jpeg_444(const cv::Mat& bgr) {
  CV_Assert(bgr.type() == CV_8UC3);
  return libjpeg_encode(bgr.data, bgr.step, bgr.size(), 3, JCS_EXT_BGR, true);
}

std::string encode_heif(const cv::Mat& image, bool avif, int orientation, int quality, int primaries) {
  const bool alpha = image.channels() == 4;
  cv::Mat rgb;
  cv::cvtColor(image, rgb, alpha ? cv::COLOR_BGRA2RGBA : cv::COLOR_BGR2RGB);
  heif_context* context = heif_context_alloc();
  heif_image* picture = nullptr;
  heif_encoder* encoder = nullptr;
  heif_encoding_options* options = heif_encoding_options_alloc();
  std::string out;
  const auto check = [&](heif_error e) {
    if (e.code == heif_error_Ok) return;
    if (encoder) heif_encoder_release(encoder);
    if (picture) heif_image_release(picture);
    heif_encoding_options_free(options);
    heif_context_free(context);
    throw std::runtime_error(std::string("libheif: ") + e.message);
  };
  check(heif_image_create(rgb.cols, rgb.rows, heif_colorspace_RGB,
                          alpha ? heif_chroma_interleaved_RGBA : heif_chroma_interleaved_RGB,
                          &picture));
  check(heif_image_add_plane(picture, heif_channel_interleaved, rgb.cols, rgb.rows, 8));
  int stride = 0;
  std::uint8_t* plane = heif_image_get_plane(picture, heif_channel_interleaved, &stride);
  for (int y = 0; y < rgb.rows; ++y)
    std::memcpy(plane + static_cast<std::ptrdiff_t>(y) * stride, rgb.ptr(y),
                rgb.cols * rgb.elemSize());
  check(heif_context_get_encoder_for_format(
      context, avif ? heif_compression_AV1 : heif_compression_HEVC, &encoder));
  check(heif_encoder_set_lossy_quality(encoder, quality));
  options->image_orientation = static_cast<heif_orientation>(orientation);
  heif_color_profile_nclx* nclx = primaries ? heif_nclx_color_profile_alloc() : nullptr;
  if (nclx) {
    nclx->color_primaries = static_cast<heif_color_primaries>(primaries);
    nclx->transfer_characteristics = heif_transfer_characteristic_IEC_61966_2_1;
    nclx->matrix_coefficients = heif_matrix_coefficients_ITU_R_BT_601_6;
    nclx->full_range_flag = 1;
    check(heif_image_set_nclx_color_profile(picture, nclx));
    options->output_nclx_profile = nclx;
    options->macOS_compatibility_workaround_no_nclx_profile = 0;
  }
  const heif_error encoded = heif_context_encode_image(context, picture, encoder, options, nullptr);
  options->output_nclx_profile = nullptr;
  if (nclx) heif_nclx_color_profile_free(nclx);
  check(encoded);
  heif_writer writer{1, [](heif_context*, const void* data, std::size_t size, void* user) {
                       static_cast<std::string*>(user)->append(static_cast<const char*>(data),
                                                               size);
                       return heif_error{heif_error_Ok, heif_suberror_Unspecified, ""};
                     }};
  check(heif_context_write(context, &writer, &out));
  heif_encoder_release(encoder);
  heif_image_release(picture);
  heif_encoding_options_free(options);
  heif_context_free(context);
  return out;
}

std::string exif_orientation_block(int orientation) {
  std::string tiff("II*\0\x08\0\0\0", 8);
  const std::uint8_t entry[] = {1,
                                0,  // one entry
                                0x12,
                                0x01,
                                3,
                                0,
                                1,
                                0,
                                0,
                                0,  // 274, SHORT, count 1
                                static_cast<std::uint8_t>(orientation),
                                static_cast<std::uint8_t>(orientation >> 8),
                                0,
                                0,
                                0,
                                0,
                                0,
                                0};  // no next directory
  tiff.append(reinterpret_cast<const char*>(entry), sizeof entry);
  return std::string("Exif\0\0", 6) + tiff;
}

std::string jpeg_with_segment(const std::string& jpeg, int marker, const std::string& payload) {
  std::size_t at = 2;
  if (jpeg.size() > 6 && static_cast<std::uint8_t>(jpeg[3]) == 0xE0) {  // after JFIF's APP0
    at += 2 + ((static_cast<std::uint8_t>(jpeg[4]) << 8) | static_cast<std::uint8_t>(jpeg[5]));
  }
  std::string segment = {'\xFF', static_cast<char>(marker), 0, 0};
  put_be16(segment, 2, static_cast<std::uint32_t>(payload.size() + 2));
  return jpeg.substr(0, at) + segment + payload + jpeg.substr(at);
}

std::string png_with_chunk(const std::string& png, const std::string& type,
                           const std::string& data) {
  const std::size_t after_ihdr = 8 + 12 + 13;
  return png.substr(0, after_ihdr) + png_chunk(type, data) + png.substr(after_ihdr);
}

std::string encode_gif(const std::vector<cv::Mat>& frames) {
  std::string out;
  int error = 0;
  GifFileType* gif = EGifOpen(&out, gif_write_string, &error);
  if (!gif) throw std::runtime_error("EGifOpen failed");
  ColorMapObject* map = GifMakeMapObject(256, nullptr);
  for (int i = 0; i < 256; ++i) {
    const cv::Vec3b c = cube_rgb(std::min(i, 215));
    map->Colors[i] = GifColorType{c[0], c[1], c[2]};
  }
  const int w = frames.front().cols, h = frames.front().rows;
  bool ok = true;
  EGifSetGifVersion(gif, true);
  ok = ok && EGifPutScreenDesc(gif, w, h, 8, 0, map) == GIF_OK;
  // NETSCAPE2.0 application extension: loop forever.
  const unsigned char app[] = {'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0'};
  const unsigned char loop[] = {1, 0, 0};
  ok = ok && EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) == GIF_OK &&
       EGifPutExtensionBlock(gif, sizeof app, app) == GIF_OK &&
       EGifPutExtensionBlock(gif, sizeof loop, loop) == GIF_OK && EGifPutExtensionTrailer(gif) == GIF_OK;
  for (const cv::Mat& f : frames) {
    GraphicsControlBlock gcb{};
    gcb.DelayTime = 10;
    gcb.TransparentColor = NO_TRANSPARENT_COLOR;
    GifByteType ext[4];
    EGifGCBToExtension(&gcb, ext);
    ok = ok && EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, ext) == GIF_OK;
    ok = ok && EGifPutImageDesc(gif, 0, 0, w, h, false, nullptr) == GIF_OK;
    std::vector<GifPixelType> line(static_cast<std::size_t>(w));
    for (int y = 0; y < h && ok; ++y) {
      for (int x = 0; x < w; ++x) line[static_cast<std::size_t>(x)] = static_cast<GifPixelType>(cube_index(f.at<cv::Vec3b>(y, x)));
      ok = EGifPutLine(gif, line.data(), w) == GIF_OK;
    }
  }
  GifFreeMapObject(map);
  if (EGifCloseFile(gif, &error) != GIF_OK || !ok) throw std::runtime_error("GIF encoding failed");
  return out;
}

namespace {

// Every ISO BMFF 'ispe' box (an image's width and height) set to claim 100000x100000.
std::string heif_bomb(std::string heif) {
  for (std::size_t p = heif.find("ispe"); p != std::string::npos && p + 16 <= heif.size();
       p = heif.find("ispe", p + 4)) {
    put_be32(heif, p + 8, 100000);
    put_be32(heif, p + 12, 100000);
  }
  return heif;
}

// What phones and old clip art give: HEIC, AVIF, EXIF orientation, ICC profiles.
template <typename Add>
void add_phone_pictures(const Add& add, const cv::Mat& good) {
  const std::string heic = encode_heif(good, false), avif = encode_heif(good, true);
  add("heic.heic", heic, "a HEIC (HEVC) picture");
  add("avif.avif", avif, "an AVIF (AV1) picture");
  add("heic_truncated.heic", heic.substr(0, heic.size() / 2), "the first half of a HEIC");
  add("avif_truncated.avif", avif.substr(0, avif.size() / 2), "the first half of an AVIF");
  add("heic_bomb.heic", heif_bomb(heic), "a HEIC whose ispe claims 100000x100000");
  add("avif_bomb.avif", heif_bomb(avif), "an AVIF whose ispe claims 100000x100000");
  cv::Mat sideways;
  cv::rotate(good, sideways, cv::ROTATE_90_COUNTERCLOCKWISE);
  add("jpeg_orientation_6.jpg",
      jpeg_with_segment(encode_jpeg(sideways), 0xE1, exif_orientation_block(6)),
      "a JPEG stored sideways with EXIF orientation 6");
  add("jpeg_orientation_9.jpg",
      jpeg_with_segment(encode_jpeg(good), 0xE1, exif_orientation_block(9)),
      "a JPEG with EXIF orientation 9 (not one of 1-8)");
  add("jpeg_icc_corrupt.jpg",
      jpeg_with_segment(encode_jpeg(good), 0xE2,
                        std::string("ICC_PROFILE\0\x01\x01", 14) + random_bytes(600, 6)),
      "a JPEG whose ICC profile is 600 random bytes");
}

}  // namespace

std::vector<CorpusFile> bad_pictures() {
  using K = CorpusKind;
  const cv::Mat good = small_character();
  const cv::Mat mask = small_mask();
  const std::string png = encode_png(good);
  const std::string jpeg = encode_jpeg(good);
  std::vector<CorpusFile> c;
  const auto add = [&c](std::string name, std::string bytes, std::string what) {
    c.push_back({std::move(name), K::picture, std::move(bytes), std::move(what)});
  };

  add("good.png", png, "a small synthetic character (control: animates)");
  add("empty.png", "", "an empty file");
  add("random.bin", random_bytes(4096, 1), "4 KiB of random bytes");
  add("text.png", "This is not a picture.\n", "text named .png");
  add("text.jpg", "This is not a picture either.\n", "text named .jpg");
  add("png_truncated.png", png.substr(0, png.size() / 2), "the first half of a PNG");
  add("jpeg_truncated.jpg", jpeg.substr(0, jpeg.size() / 2), "the first half of a JPEG");
  {
    std::string bad = png;
    const std::size_t idat = find_png_chunk(bad, "IDAT");
    bad[idat + 8 + 10] = static_cast<char>(bad[idat + 8 + 10] ^ 0x5A);  // data changed, CRC kept
    add("png_bad_crc.png", bad, "a PNG with one IDAT byte changed (CRC mismatch)");
  }
  {
    // Valid CRCs, but the image data is not a zlib stream.
    std::string ihdr = png.substr(16, 13);
    add("png_bad_zlib.png",
        png.substr(0, 8) + png_chunk("IHDR", ihdr) + png_chunk("IDAT", "\x78\x9c" + random_bytes(200, 2)) +
            png_chunk("IEND", ""),
        "a PNG whose IDAT is not a zlib stream (CRCs valid)");
  }
  {
    std::string ihdr = png.substr(16, 13);
    put_be32(ihdr, 0, 100000);
    put_be32(ihdr, 4, 100000);
    add("png_bomb.png",
        png.substr(0, 8) + png_chunk("IHDR", ihdr) + png_chunk("IDAT", "\x78\x9c\x03\x00\x00\x00\x00\x01") +
            png_chunk("IEND", ""),
        "a valid PNG header claiming 100000x100000 (10 GP)");
  }
  {
    std::string bomb = jpeg;
    const std::size_t sof = find_jpeg_sof(bomb);
    put_be16(bomb, sof + 5, 65535);  // height
    put_be16(bomb, sof + 7, 65535);  // width: 65535 is the most a JPEG header can claim
    add("jpeg_bomb.jpg", bomb, "a JPEG header claiming 65535x65535 (4.3 GP, the JPEG maximum)");
  }
  {
    std::string corrupt = jpeg;
    const std::size_t scan = find_jpeg_scan_data(corrupt);
    const std::string noise = random_bytes(64, 3);
    for (std::size_t i = 0; i < noise.size(); ++i) {
      char& b = corrupt[scan + (corrupt.size() - scan) / 3 + i];
      b = noise[i] == '\xFF' ? '\x00' : noise[i];  // no markers inside the scan
    }
    add("jpeg_corrupt.jpg", corrupt, "a JPEG with 64 bytes of its scan overwritten");
  }
  add("pnm_bomb.ppm", "P6\n100000 100000\n255\n" + random_bytes(64, 4), "a PPM header claiming 100000x100000");
  {
    std::string bmp(54, '\0');
    bmp[0] = 'B';
    bmp[1] = 'M';
    bmp[14] = 40;  // BITMAPINFOHEADER
    for (int i = 0; i < 4; ++i) {
      bmp[static_cast<std::size_t>(18 + i)] = static_cast<char>((100000 >> (8 * i)) & 0xFF);
      bmp[static_cast<std::size_t>(22 + i)] = static_cast<char>((100000 >> (8 * i)) & 0xFF);
    }
    bmp[26] = 1;
    bmp[28] = 24;
    add("bmp_bomb.bmp", bmp, "a BMP header claiming 100000x100000");
  }
  {
    // The other formats, cut short or damaged: OpenCV's decoders see these (PNG and JPEG not).
    const auto encoded = [&good](const char* ext) {
      std::vector<std::uint8_t> buf;
      cv::imencode(ext, good, buf);
      return to_string(buf);
    };
    const std::string bmp = encoded(".bmp"), tiff = encoded(".tiff"), webp = encoded(".webp"),
                      ppm = encoded(".ppm");
    add("bmp_truncated.bmp", bmp.substr(0, bmp.size() / 2), "the first half of a BMP");
    add("tiff_truncated.tiff", tiff.substr(0, tiff.size() / 2), "the first half of a TIFF");
    add("webp_truncated.webp", webp.substr(0, webp.size() / 2), "the first half of a WebP");
    add("ppm_truncated.ppm", ppm.substr(0, ppm.size() / 2), "the first half of a PPM");
    add("pgm_bad_maxval.pgm", "P5\n4 4\n0\n" + std::string(16, '\x10'), "a PGM with maxval 0");
  }
  add("tiny_1x1.png", encode_png(cv::Mat(1, 1, CV_8UC3, cv::Scalar(40, 40, 200))), "1x1 pixel");
  {
    cv::Mat tall(5000, 1, CV_8UC3), wide(1, 5000, CV_8UC3);
    cv::randu(tall, 0, 255);
    cv::randu(wide, 0, 255);
    add("thin_1x5000.png", encode_png(tall), "1 pixel wide, 5000 tall");
    add("thin_5000x1.png", encode_png(wide), "5000 pixels wide, 1 tall");
  }
  {
    cv::Mat deep;
    good.convertTo(deep, CV_16UC3, 257.0);
    add("deep_16bit.png", encode_png(deep), "16 bits per channel");
  }
  cv::Mat grey;
  cv::cvtColor(good, grey, cv::COLOR_BGR2GRAY);
  add("grey.png", encode_png(grey), "8-bit grey");
  add("grey_alpha.png", encode_png_grey_alpha(grey, mask), "grey + alpha (the character opaque)");
  add("palette.png", encode_png_palette(good), "8-bit palette");
  add("cmyk.jpg", encode_jpeg_cmyk(good), "a CMYK JPEG (Adobe, inverted)");
  {
    cv::Mat flipped;
    cv::flip(good, flipped, 1);
    add("animated.gif", encode_gif({good, flipped}), "an animated GIF, 2 frames");
  }
  add("single_frame.gif", encode_gif({good}), "a GIF of one frame (6x6x6 palette)");
  add_phone_pictures(add, good);
  add("transparent.png", encode_png(cv::Mat(kSmallSize, CV_8UC4, cv::Scalar(40, 40, 200, 0))),
      "RGBA, every pixel fully transparent");
  add("uniform.png", encode_png(cv::Mat(kSmallSize, CV_8UC3, cv::Scalar(9, 99, 199))), "one flat colour");
  {
    // The figure's body colour fills the frame; the head is inside it: no background anywhere.
    cv::Mat all(kSmallSize, CV_8UC3, cv::Scalar(40, 40, 200));
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> noise(-12, 12);
    for (int y = 0; y < all.rows; ++y)
      for (int x = 0; x < all.cols; ++x)
        for (int k = 0; k < 3; ++k) all.at<cv::Vec3b>(y, x)[k] = cv::saturate_cast<uchar>(all.at<cv::Vec3b>(y, x)[k] + noise(rng));
    cv::circle(all, {kSmallSize.width / 2, kSmallSize.height / 2}, kSmallSize.height / 4, cv::Scalar(140, 200, 250), cv::FILLED);
    add("all_character.png", encode_png(all), "the character fills the frame (no background)");
  }
  {
    cv::Mat opaque;
    cv::cvtColor(good, opaque, cv::COLOR_BGR2BGRA);  // alpha 255 everywhere
    add("opaque_rgba.png", encode_png(opaque), "RGBA, every pixel opaque (the alpha says: all character)");
  }
  {
    cv::Mat other, other_mask;
    draw_character({kSmallSize.height, kSmallSize.width}, other, other_mask);
    add("second_pose_wrong_size.png", encode_png(other), "a second pose of another size (80x96 for 96x80)");
  }
  return c;
}

std::vector<CorpusFile> bad_json(bool include_huge) {
  using K = CorpusKind;
  std::vector<CorpusFile> c;
  const auto handles = [&c](std::string name, std::string bytes, std::string what) {
    c.push_back({std::move(name), K::handles, std::move(bytes), std::move(what)});
  };
  const auto config = [&c](std::string name, std::string bytes, std::string what) {
    c.push_back({std::move(name), K::config, std::move(bytes), std::move(what)});
  };
  const std::string good_handles = R"([{"from": [48, 30], "to": [52, 26]}, {"from": [48, 60], "to": [48, 60]}])";
  handles("handles_good.json", good_handles, "two handles inside the picture (control)");
  handles("handles_malformed.json", R"([{"from": [48, 30] "to": [52, 26]}])", "a missing comma");
  handles("handles_truncated.json", good_handles.substr(0, good_handles.size() / 2), "the first half of a file");
  handles("handles_not_numbers.json", R"([{"from": ["x", 30], "to": [52, 26]}])", "a coordinate that is a string");
  handles("handles_outside.json", R"([{"from": [1e308, 30], "to": [-5, 26]}])", "a huge and a negative coordinate");
  handles("handles_empty.json", "[]", "an empty list");
  handles("handles_overflow.json", R"([{"from": [1e999, 30], "to": [52, 26]}])", "a number beyond double");
  handles("handles_deep.json", std::string(100000, '[') + std::string(100000, ']'), "100000 nested lists");
  if (include_huge) {
    handles("handles_huge.json", "[" + std::string(17u << 20, ' ') + good_handles.substr(1),
            "17 MiB (the limit is 16 MiB)");
  }
  config("config_good.json", R"({"schedule": {"frames": 4, "fps": 8}})", "a partial config (control)");
  config("config_malformed.json", R"({"schedule": {"frames": 4,}})", "a trailing comma");
  config("config_truncated.json", R"({"schedule": {"frames": 4, "fp)", "cut in the middle of a key");
  config("config_nan.json", R"({"schedule": {"fps": NaN}})", "NaN (not JSON)");
  config("config_negative.json", R"({"schedule": {"hold": -3}})", "a negative hold");
  config("config_zero.json", R"({"schedule": {"fps": 0}})", "a zero frame rate");
  config("config_huge_value.json", R"({"schedule": {"fps": 1e308}})", "a frame rate of 1e308");
  config("config_overflow.json", R"({"schedule": {"fps": 1e999}})", "a number beyond double");
  config("config_int_overflow.json", R"({"fit": {"kernels": 99999999999999999999}})", "an integer beyond 64 bits");
  config("config_unknown_key.json", R"({"schedule": {"frame": 4}})", "a misspelt key");
  config("config_deep.json", std::string(100000, '[') + std::string(100000, ']'), "100000 nested lists");
  {
    // An inline mask whose PNG header claims 30000x30000 (0.9 GP: under OpenCV's own limit).
    std::string ihdr(13, '\0');
    put_be32(ihdr, 0, 30000);
    put_be32(ihdr, 4, 30000);
    ihdr[8] = 8;  // depth; colour type 0 = grey
    const std::string bomb = std::string("\x89PNG\r\n\x1a\n", 8) + png_chunk("IHDR", ihdr) +
                             png_chunk("IDAT", "\x78\x9c\x03\x00\x00\x00\x00\x01") + png_chunk("IEND", "");
    static const char* const b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string text;
    for (std::size_t i = 0; i < bomb.size(); i += 3) {
      std::uint32_t n = static_cast<std::uint8_t>(bomb[i]) << 16;
      if (i + 1 < bomb.size()) n |= static_cast<std::uint8_t>(bomb[i + 1]) << 8;
      if (i + 2 < bomb.size()) n |= static_cast<std::uint8_t>(bomb[i + 2]);
      text += b64[(n >> 18) & 63];
      text += b64[(n >> 12) & 63];
      text += i + 1 < bomb.size() ? b64[(n >> 6) & 63] : '=';
      text += i + 2 < bomb.size() ? b64[n & 63] : '=';
    }
    config("config_mask_bomb.json", R"({"extract": {"hint_mask": "png:)" + text + "\"}}",
           "an inline mask PNG claiming 30000x30000");
  }
  if (include_huge) {
    config("config_huge.json", "{" + std::string(17u << 20, ' ') + R"("seed": 3})", "17 MiB (the limit is 16 MiB)");
  }
  return c;
}

void write_corpus(const fs::path& folder, const std::vector<CorpusFile>& files) {
  fs::create_directories(folder);
  for (const CorpusFile& f : files) {
    std::ofstream out(folder / f.name, std::ios::binary | std::ios::trunc);
    out.write(f.bytes.data(), static_cast<std::streamsize>(f.bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + (folder / f.name).string());
  }
}

}  // namespace charanim::test
