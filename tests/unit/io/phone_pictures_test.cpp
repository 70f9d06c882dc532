// Pictures as phones and old clip art give them: EXIF orientation (JPEG, PNG eXIf, TIFF, WebP),
// embedded ICC profiles (Display P3, Adobe RGB), HEIC / AVIF, single-frame and animated GIF. The
// files are made here from real portraits; the expected pixels come from the upright picture
// encoded with the same settings, from Little CMS's own transform, or from the source picture.

#include <cstddef>
#include <cstdio>

#include <gif_lib.h>
#include <jpeglib.h>
#include <lcms2.h>
#include <tiffio.h>
#include <webp/encode.h>
#include <webp/mux.h>
#include <zlib.h>

#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/io/image_io.hpp"
#include "support/bad_inputs.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {
namespace fs = std::filesystem;

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

Image decode(const std::string& bytes, const std::string& name = "test") {
  return decode_image(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()),
                      name);
}

double max_difference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  double m = 0;
  cv::minMaxLoc(d.reshape(1), nullptr, &m);
  return m;
}

double mean_difference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar s = cv::mean(d);
  return (s[0] + s[1] + s[2]) / a.channels();
}

// The stored pixels of a picture shown upright after EXIF `orientation`: its inverse applied.
cv::Mat stored_for(const cv::Mat& upright, int orientation) {
  cv::Mat out;
  switch (orientation) {
    case 3:
      cv::rotate(upright, out, cv::ROTATE_180);
      break;
    case 6:
      cv::rotate(upright, out, cv::ROTATE_90_COUNTERCLOCKWISE);
      break;
    case 8:
      cv::rotate(upright, out, cv::ROTATE_90_CLOCKWISE);
      break;
    default:
      out = upright.clone();
      break;
  }
  return out;
}

using test::encode_jpeg_444;

// A small portrait (144×160) whose every 8×8 JPEG block is one colour: a
// block holds only its DC coefficient then, which no turn of the block changes, so that JPEGs of
// the picture stored in any orientation decode to exactly the same upright pixels.
cv::Mat blocky_portrait(const fs::path& data) {
  const cv::Mat full = cv::imread((data / "portraits/mls_toy.jpg").string(), cv::IMREAD_COLOR);
  cv::Mat small, blocky;
  cv::resize(full, small, {18, 20}, 0, 0, cv::INTER_AREA);
  cv::resize(small, blocky, {144, 160}, 0, 0, cv::INTER_NEAREST);
  return blocky;
}

cv::Mat portrait(const fs::path& data, const std::string& name, cv::Size size) {
  const cv::Mat full = cv::imread((data / name).string(), cv::IMREAD_UNCHANGED);
  cv::Mat small;
  cv::resize(full, small, size, 0, 0, cv::INTER_AREA);
  return small;
}

TEST(Orientation, JpegOrientations368ReadAsTheUprightFile) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const cv::Mat upright = blocky_portrait(data);
  const Image reference = decode(encode_jpeg_444(upright));
  for (int orientation : {3, 6, 8}) {
    SCOPED_TRACE(orientation);
    const std::string jpeg =
        test::jpeg_with_segment(encode_jpeg_444(stored_for(upright, orientation)), 0xE1,
                                test::exif_orientation_block(orientation));
    const Image read = decode(jpeg);
    ASSERT_EQ(read.size(), reference.size());
    EXPECT_EQ(max_difference(read.bgr, reference.bgr), 0);
    EXPECT_EQ(read.orientation, orientation);
    const std::optional<ImageHeader> header =
        probe_header(std::span(reinterpret_cast<const std::uint8_t*>(jpeg.data()), jpeg.size()));
    ASSERT_TRUE(header);
    EXPECT_EQ(cv::Size(header->width, header->height), reference.size());  // upright, from the header
    EXPECT_EQ(header->orientation, orientation);
  }
}

TEST(Orientation, NaturalJpegReadsUprightWithinCodingNoise) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const cv::Mat upright = portrait(data, "portraits/mls_toy.jpg", {144, 160});
  const Image reference = decode(encode_jpeg_444(upright));
  for (int orientation : {3, 6, 8}) {
    SCOPED_TRACE(orientation);
    const Image read =
        decode(test::jpeg_with_segment(encode_jpeg_444(stored_for(upright, orientation)), 0xE1,
                                       test::exif_orientation_block(orientation)));
    ASSERT_EQ(read.size(), reference.size());
    const double mean = mean_difference(read.bgr, reference.bgr);
    std::printf("orientation %d, natural JPEG: mean |upright - read| %.3f levels\n", orientation,
                mean);
    EXPECT_LT(mean, 1.0);  // the coding noise of two encodings, not a turned picture (~40)
  }
}

TEST(Orientation, AnimateOfAnOrientedJpegEqualsAnimateOfTheUprightOne) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  test::ScratchDir dir;
  const cv::Mat upright = blocky_portrait(data);
  write_file(dir / "upright.jpg", encode_jpeg_444(upright));
  write_file(dir / "six.jpg", test::jpeg_with_segment(encode_jpeg_444(stored_for(upright, 6)), 0xE1,
                                                      test::exif_orientation_block(6)));
  for (const char* name : {"upright", "six"}) {
    const test::CliResult r =
        test::run_cli({"animate", (dir / (std::string(name) + ".jpg")).string(), "-o",
                       (dir / (std::string(name) + ".gif")).string(), "--frames", "4", "-q",
                       "--report", (dir / (std::string(name) + ".json")).string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(test::slurp(dir / "six.gif"), test::slurp(dir / "upright.gif"));
  const nlohmann::json report = nlohmann::json::parse(test::slurp(dir / "six.json"));
  EXPECT_EQ(report["input"]["width"], 144);
  EXPECT_EQ(report["input"]["height"], 160);
  EXPECT_EQ(report["input"]["orientation"], 6);
}

TEST(Orientation, PngExifTurnsPixelsAndAlpha) {
  cv::Mat bgr, mask;
  test::draw_character({60, 40}, bgr, mask);
  cv::Mat bgra;
  cv::merge(std::vector<cv::Mat>{bgr, mask}, bgra);  // 3 + 1 channels
  for (int orientation : {3, 6, 8}) {
    SCOPED_TRACE(orientation);
    const std::string exif =
        test::exif_orientation_block(orientation).substr(6);  // eXIf: no "Exif\0\0"
    const Image read =
        decode(test::png_with_chunk(test::encode_png(stored_for(bgra, orientation)), "eXIf", exif));
    ASSERT_EQ(read.size(), bgr.size());
    EXPECT_EQ(max_difference(read.bgr, bgr), 0);
    EXPECT_EQ(max_difference(read.alpha, mask), 0);
  }
}

// A TIFF with the Orientation tag, written by libtiff.
std::string tiff_with_orientation(const fs::path& path, const cv::Mat& bgr, int orientation) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  TIFF* tiff = TIFFOpen(path.c_str(), "w");
  EXPECT_NE(tiff, nullptr);
  TIFFSetField(tiff, TIFFTAG_IMAGEWIDTH, rgb.cols);
  TIFFSetField(tiff, TIFFTAG_IMAGELENGTH, rgb.rows);
  TIFFSetField(tiff, TIFFTAG_SAMPLESPERPIXEL, 3);
  TIFFSetField(tiff, TIFFTAG_BITSPERSAMPLE, 8);
  TIFFSetField(tiff, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_RGB);
  TIFFSetField(tiff, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tiff, TIFFTAG_ORIENTATION, orientation);
  TIFFSetField(tiff, TIFFTAG_ROWSPERSTRIP, rgb.rows);
  for (int y = 0; y < rgb.rows; ++y)
    TIFFWriteScanline(tiff, rgb.ptr(y), static_cast<std::uint32_t>(y), 0);
  TIFFClose(tiff);
  return test::slurp(path);
}

TEST(Orientation, TiffAndWebpWithOrientation) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  test::ScratchDir dir;
  const cv::Mat upright = portrait(data, "portraits/mls_toy.jpg", {72, 80});
  for (int orientation : {3, 6, 8}) {
    SCOPED_TRACE(orientation);
    const cv::Mat stored = stored_for(upright, orientation);
    const Image tiff = decode(tiff_with_orientation(dir / "o.tiff", stored, orientation));
    ASSERT_EQ(tiff.size(), upright.size());
    EXPECT_EQ(max_difference(tiff.bgr, upright), 0);

    std::uint8_t* encoded = nullptr;
    const std::size_t size = WebPEncodeLosslessBGR(stored.data, stored.cols, stored.rows,
                                                   static_cast<int>(stored.step), &encoded);
    ASSERT_GT(size, 0u);
    WebPMux* mux = WebPMuxNew();
    const WebPData image{encoded, size};
    const std::string exif = test::exif_orientation_block(orientation).substr(6);
    const WebPData exif_data{reinterpret_cast<const std::uint8_t*>(exif.data()), exif.size()};
    WebPData assembled{};
    ASSERT_EQ(WebPMuxSetImage(mux, &image, 1), WEBP_MUX_OK);
    ASSERT_EQ(WebPMuxSetChunk(mux, "EXIF", &exif_data, 1), WEBP_MUX_OK);
    ASSERT_EQ(WebPMuxAssemble(mux, &assembled), WEBP_MUX_OK);
    const std::string webp(reinterpret_cast<const char*>(assembled.bytes), assembled.size);
    WebPDataClear(&assembled);
    WebPMuxDelete(mux);
    WebPFree(encoded);
    const Image read = decode(webp);
    ASSERT_EQ(read.size(), upright.size());
    EXPECT_EQ(max_difference(read.bgr, upright), 0);
  }
}

TEST(Orientation, ValueOutsideOneToEightIsAnInputError) {
  const std::string jpeg =
      test::jpeg_with_segment(test::encode_jpeg(cv::Mat(16, 16, CV_8UC3, cv::Scalar(9, 99, 199))),
                              0xE1, test::exif_orientation_block(9));
  try {
    decode(jpeg, "nine.jpg");
    FAIL() << "orientation 9 read";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::input);
    EXPECT_NE(std::string(e.what()).find("EXIF orientation 9 is not one of 1-8"), std::string::npos)
        << e.what();
  }
}

// ---- Colour profiles.

struct LcmsProfile {
  cmsHPROFILE handle;
  ~LcmsProfile() { cmsCloseProfile(handle); }
};

// Display P3 (DCI-P3 primaries, D65, sRGB curve) and Adobe RGB (1998) (gamma 563/256), made with
// Little CMS.
cmsHPROFILE make_profile(bool p3) {
  const cmsCIExyY d65{0.3127, 0.3290, 1.0};
  const cmsCIExyYTRIPLE primaries =
      p3 ? cmsCIExyYTRIPLE{{0.680, 0.320, 1}, {0.265, 0.690, 1}, {0.150, 0.060, 1}}
         : cmsCIExyYTRIPLE{{0.640, 0.330, 1}, {0.210, 0.710, 1}, {0.150, 0.060, 1}};
  const cmsFloat64Number srgb[5] = {2.4, 1.0 / 1.055, 0.055 / 1.055, 1.0 / 12.92, 0.04045};
  cmsToneCurve* curve =
      p3 ? cmsBuildParametricToneCurve(nullptr, 4, srgb) : cmsBuildGamma(nullptr, 563.0 / 256.0);
  cmsToneCurve* curves[3] = {curve, curve, curve};
  cmsHPROFILE profile = cmsCreateRGBProfile(&d65, &primaries, curves);
  cmsFreeToneCurve(curve);
  return profile;
}

std::string profile_bytes(cmsHPROFILE profile) {
  cmsUInt32Number size = 0;
  cmsSaveProfileToMem(profile, nullptr, &size);
  std::string bytes(size, '\0');
  cmsSaveProfileToMem(profile, bytes.data(), &size);
  return bytes;
}

// What Little CMS itself makes of `bgr` in `profile`, in sRGB (perceptual intent).
cv::Mat lcms_to_srgb(const cv::Mat& bgr, cmsHPROFILE profile) {
  const LcmsProfile srgb{cmsCreate_sRGBProfile()};
  cmsHTRANSFORM t =
      cmsCreateTransform(profile, TYPE_BGR_8, srgb.handle, TYPE_BGR_8, INTENT_PERCEPTUAL, 0);
  cv::Mat out(bgr.size(), CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y)
    cmsDoTransform(t, bgr.ptr(y), out.ptr(y), static_cast<cmsUInt32Number>(bgr.cols));
  cmsDeleteTransform(t);
  return out;
}

// PNG iCCP: a name, compression method 0, the zlib-compressed profile (PNG 11.3.3.3).
std::string iccp_chunk(const std::string& icc) {
  uLongf size = compressBound(static_cast<uLong>(icc.size()));
  std::string z(size, '\0');
  compress(reinterpret_cast<Bytef*>(z.data()), &size, reinterpret_cast<const Bytef*>(icc.data()),
           static_cast<uLong>(icc.size()));
  z.resize(size);
  return std::string("test\0\0", 6) + z;
}

TEST(ColourProfile, DisplayP3AndAdobeRgbReadAsLittleCmsConvertsThem) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const cv::Mat picture = portrait(data, "portraits/opencv_baboon.jpg", {128, 128});
  for (const bool p3 : {true, false}) {
    SCOPED_TRACE(p3 ? "Display P3" : "Adobe RGB");
    const LcmsProfile profile{make_profile(p3)};
    const std::string icc = profile_bytes(profile.handle);
    const cv::Mat expected = lcms_to_srgb(picture, profile.handle);

    const Image png =
        decode(test::png_with_chunk(test::encode_png(picture), "iCCP", iccp_chunk(icc)));
    const double png_mean = mean_difference(png.bgr, expected);
    const double untouched = mean_difference(picture, expected);

    const std::string plain_jpeg = encode_jpeg_444(picture);
    const cv::Mat jpeg_pixels = decode(plain_jpeg).bgr;
    const Image jpeg = decode(
        test::jpeg_with_segment(plain_jpeg, 0xE2, std::string("ICC_PROFILE\0\1\1", 14) + icc));
    const double jpeg_mean = mean_difference(jpeg.bgr, lcms_to_srgb(jpeg_pixels, profile.handle));
    std::printf("%s: mean |read - lcms2| PNG %.3f, JPEG %.3f levels (profile ignored: %.2f)\n",
                p3 ? "Display P3" : "Adobe RGB", png_mean, jpeg_mean, untouched);
    EXPECT_LE(png_mean, 2.0);
    EXPECT_LE(jpeg_mean, 2.0);
    EXPECT_GT(untouched, 2.0);  // the profile matters: reading it as sRGB would be off
  }
}

TEST(ColourProfile, AnSrgbProfileLeavesThePixelsAsTheyAre) {
  cv::Mat bgr, mask;
  test::draw_character(test::kSmallSize, bgr, mask);
  const LcmsProfile srgb{cmsCreate_sRGBProfile()};
  const Image read = decode(test::png_with_chunk(test::encode_png(bgr), "iCCP", iccp_chunk(profile_bytes(srgb.handle))));
  EXPECT_EQ(max_difference(read.bgr, bgr), 0);
}

TEST(ColourProfile, CorruptProfileIsAnInputError) {
  const std::string jpeg =
      test::jpeg_with_segment(test::encode_jpeg(cv::Mat(16, 16, CV_8UC3, cv::Scalar(9, 99, 199))),
                              0xE2, std::string("ICC_PROFILE\0\1\1", 14) + std::string(300, 'x'));
  try {
    decode(jpeg, "icc.jpg");
    FAIL() << "corrupt profile read";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::input);
    EXPECT_NE(std::string(e.what()).find("ICC colour profile is corrupt"), std::string::npos)
        << e.what();
  }
}

// ---- HEIC and AVIF.

std::optional<fs::path> heif_enc() {
  for (const char* dir : {"/usr/bin", "/usr/local/bin"}) {
    if (fs::exists(fs::path(dir) / "heif-enc")) return fs::path(dir) / "heif-enc";
  }
  return std::nullopt;
}

double psnr(const cv::Mat& a, const cv::Mat& b) { return cv::PSNR(a, b); }

TEST(Heif, HeicAndAvifFromHeifEncReadWithin35dB) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const std::optional<fs::path> enc = heif_enc();
  if (!enc) GTEST_SKIP() << "heif-enc (libheif-examples) not installed";
  test::ScratchDir dir;
  const cv::Mat picture = portrait(data, "portraits/painting_mona-lisa.jpg", {190, 224});
  cv::imwrite((dir / "source.png").string(), picture);
  for (const char* ext : {"heic", "avif"}) {
    SCOPED_TRACE(ext);
    const fs::path out = dir / (std::string("p.") + ext);
    const std::string command = enc->string() + " -q 90 -o " + out.string() + " " +
                                (dir / "source.png").string() + " > /dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0);
    const Image read = read_image(out);
    ASSERT_EQ(read.size(), picture.size());
    EXPECT_FALSE(read.has_alpha());
    const double db = psnr(read.bgr, picture);
    std::printf("%s from heif-enc -q 90: PSNR %.2f dB\n", ext, db);
    EXPECT_GE(db, 35.0);
  }
}

TEST(Heif, AlphaPassesThrough) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const std::optional<fs::path> enc = heif_enc();
  if (!enc) GTEST_SKIP() << "heif-enc (libheif-examples) not installed";
  test::ScratchDir dir;
  const cv::Mat bgra = portrait(data, "faces/wesnoth_humans_mage-red.png", {200, 200});
  ASSERT_EQ(bgra.channels(), 4);
  cv::imwrite((dir / "source.png").string(), bgra);
  for (const char* ext : {"heic", "avif"}) {
    SCOPED_TRACE(ext);
    const fs::path out = dir / (std::string("a.") + ext);
    const std::string command = enc->string() + " -q 90 -o " + out.string() + " " +
                                (dir / "source.png").string() + " > /dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0);
    const Image read = read_image(out);
    ASSERT_TRUE(read.has_alpha());
    cv::Mat alpha;
    cv::extractChannel(bgra, alpha, 3);
    const double db = psnr(read.alpha, alpha);
    std::printf("%s alpha from heif-enc -q 90: PSNR %.2f dB\n", ext, db);
    EXPECT_GE(db, 35.0);
  }
}

TEST(Heif, NclxDisplayP3PrimariesAreConvertedToSrgb) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const cv::Mat picture = portrait(data, "portraits/opencv_baboon.jpg", {128, 128});
  // The same pixels coded twice, once tagged BT.709 (sRGB's primaries), once SMPTE EG 432 (P3).
  const Image srgb = decode(test::encode_heif(picture, false, 1, 90, 1));
  const Image p3 = decode(test::encode_heif(picture, false, 1, 90, 12));
  const LcmsProfile profile{make_profile(true)};
  const double mean = mean_difference(p3.bgr, lcms_to_srgb(srgb.bgr, profile.handle));
  std::printf("HEIC tagged nclx P3: mean |read - lcms2| %.3f levels (as sRGB: %.2f)\n", mean,
              mean_difference(p3.bgr, srgb.bgr));
  EXPECT_LE(mean, 2.0);
  EXPECT_GT(mean_difference(p3.bgr, srgb.bgr), 2.0);
}

TEST(Heif, OrientedHeicReadsUpright) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  const cv::Mat upright = portrait(data, "portraits/mls_toy.jpg", {144, 160});
  for (int orientation : {3, 6, 8}) {
    SCOPED_TRACE(orientation);
    const Image read =
        decode(test::encode_heif(stored_for(upright, orientation), false, orientation));
    ASSERT_EQ(read.size(), upright.size());
    const double db = psnr(read.bgr, upright);
    std::printf("HEIC with irot for orientation %d: PSNR %.2f dB against the upright picture\n",
                orientation, db);
    EXPECT_GE(db, 35.0);
  }
}

TEST(Heif, PixelLimitFromTheHeaderBeforeDecoding) {
  const std::string heic =
      test::encode_heif(cv::Mat(64, 96, CV_8UC3, cv::Scalar(30, 60, 90)), false);
  const std::optional<ImageHeader> header =
      probe_header(std::span(reinterpret_cast<const std::uint8_t*>(heic.data()), heic.size()));
  ASSERT_TRUE(header);
  EXPECT_EQ(header->format, "heif");
  EXPECT_EQ(header->width, 96);
  EXPECT_EQ(header->height, 64);
  ReadOptions small;
  small.max_pixels = 96 * 64 - 1;
  try {
    decode_image(std::span(reinterpret_cast<const std::uint8_t*>(heic.data()), heic.size()),
                 "big.heic", small);
    FAIL() << "over the limit read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--max-pixels"), std::string::npos) << e.what();
  }
}

// ---- GIF.

TEST(Gif, SingleFrameReadsAndAnimates) {
  cv::Mat bgr, mask;
  test::draw_character(test::kSmallSize, bgr, mask);
  const std::string gif = test::encode_gif({bgr});
  const Image read = decode(gif);
  ASSERT_EQ(read.size(), bgr.size());
  EXPECT_FALSE(read.has_alpha());
  EXPECT_LT(mean_difference(read.bgr, bgr), 26.0);  // the 6×6×6 palette's rounding, at most 25.5

  test::ScratchDir dir;
  write_file(dir / "one.gif", gif);
  const test::CliResult r = test::run_cli({"animate", (dir / "one.gif").string(), "-o",
                                           (dir / "out.gif").string(), "--frames", "4", "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "out.gif"));
}

int append_to_string(GifFileType* gif, const GifByteType* data, int n) {
  static_cast<std::string*>(gif->UserData)->append(reinterpret_cast<const char*>(data), static_cast<std::size_t>(n));
  return n;
}

// A 12×10 screen holding one interlaced 6×8 frame at (3, 1) whose colour index 1 is transparent,
// and no trailer (many GIF writers stop after the last frame).
std::string gif_frame_on_screen() {
  std::string out;
  int error = 0;
  GifFileType* gif = EGifOpen(&out, append_to_string, &error);
  ColorMapObject* map = GifMakeMapObject(4, nullptr);
  map->Colors[0] = {200, 10, 10};
  map->Colors[1] = {0, 255, 0};
  map->Colors[2] = {10, 10, 200};
  map->Colors[3] = {250, 250, 250};
  EGifSetGifVersion(gif, true);
  EGifPutScreenDesc(gif, 12, 10, 2, 0, map);
  GraphicsControlBlock gcb{};
  gcb.TransparentColor = 1;
  GifByteType ext[4];
  EGifGCBToExtension(&gcb, ext);
  EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, ext);
  EGifPutImageDesc(gif, 3, 1, 6, 8, true, nullptr);
  static constexpr int kOrder[8] = {0, 4, 2, 6, 1, 3, 5, 7};  // rows of an interlaced 8-row frame
  for (int y : kOrder) {
    GifPixelType line[6];
    for (int x = 0; x < 6; ++x) line[x] = static_cast<GifPixelType>((x + y) % 4);
    EGifPutLine(gif, line, 6);
  }
  EGifCloseFile(gif, &error);
  GifFreeMapObject(map);
  return out.substr(0, out.size() - 1);  // the trailer ';' dropped
}

TEST(Gif, FrameOnTheScreenWithTransparencyAndInterlace) {
  const Image read = decode(gif_frame_on_screen());
  ASSERT_EQ(read.size(), cv::Size(12, 10));
  ASSERT_TRUE(read.has_alpha());
  const cv::Vec3b colours[4] = {{10, 10, 200}, {0, 255, 0}, {200, 10, 10}, {250, 250, 250}};  // BGR
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 12; ++x) {
      const bool inside = x >= 3 && x < 9 && y >= 1 && y < 9;
      const int index = inside ? (x - 3 + y - 1) % 4 : -1;
      SCOPED_TRACE(cv::format("(%d, %d)", x, y));
      EXPECT_EQ(read.alpha.at<uchar>(y, x), inside && index != 1 ? 255 : 0);
      if (inside && index != 1) EXPECT_EQ(read.bgr.at<cv::Vec3b>(y, x), colours[index]);
    }
  }
}

TEST(Gif, AnimatedGifIsRefusedWithItsReason) {
  cv::Mat bgr, mask, flipped;
  test::draw_character(test::kSmallSize, bgr, mask);
  cv::flip(bgr, flipped, 1);
  test::ScratchDir dir;
  write_file(dir / "two.gif", test::encode_gif({bgr, flipped}));
  const test::CliResult r = test::run_cli({"animate", (dir / "two.gif").string(), "-o",
                                           (dir / "out.gif").string(), "--frames", "4", "-q"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("animated GIF: charanim animates one still picture; pass one frame"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.gif"));
}

}  // namespace
}  // namespace charanim
