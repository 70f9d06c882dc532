// Writes the fuzzers' seed corpora from the bad-input corpus (tests/support/bad_inputs.hpp):
//   charanim_fuzz_seeds OUTDIR   →  OUTDIR/image/, OUTDIR/json/, OUTDIR/animate/
// image: every picture of the corpus plus small pictures in every format and layout (HEIC and
// AVIF with alpha and a turn, an EXIF-turned JPEG);
// json: every handles and config file (the 17 MiB ones left out) plus a full saved config;
// animate: small pictures, each behind a few 4-byte option prefixes (animate_fuzzer.cpp).

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/pipeline/config.hpp"
#include "support/bad_inputs.hpp"

namespace {

namespace fs = std::filesystem;
using charanim::test::CorpusFile;
using charanim::test::CorpusKind;

std::string encode(const cv::Mat& m, const std::string& ext) {
  std::vector<std::uint8_t> buf;
  cv::imencode(ext, m, buf);
  return std::string(buf.begin(), buf.end());
}

// Small pictures fit to animate, in every format and layout charanim reads.
std::vector<CorpusFile> small_pictures(cv::Size size) {
  using namespace charanim::test;
  cv::Mat bgr, mask, grey, bgra;
  draw_character(size, bgr, mask);
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  std::vector<cv::Mat> planes;
  cv::split(bgr, planes);
  planes.push_back(mask);
  cv::merge(planes, bgra);  // the character opaque, the background transparent
  const std::string s = std::to_string(size.width) + "x" + std::to_string(size.height);
  return {{"small_" + s + ".png", CorpusKind::picture, encode_png(bgr), ""},
          {"small_" + s + "_alpha.png", CorpusKind::picture, encode_png(bgra), ""},
          {"small_" + s + "_grey.png", CorpusKind::picture, encode_png(grey), ""},
          {"small_" + s + "_palette.png", CorpusKind::picture, encode_png_palette(bgr), ""},
          {"small_" + s + "_grey_alpha.png", CorpusKind::picture, encode_png_grey_alpha(grey, mask), ""},
          {"small_" + s + ".jpg", CorpusKind::picture, encode_jpeg(bgr), ""},
          {"small_" + s + "_grey.jpg", CorpusKind::picture, encode_jpeg(grey), ""},
          {"small_" + s + "_cmyk.jpg", CorpusKind::picture, encode_jpeg_cmyk(bgr), ""},
          {"small_" + s + ".bmp", CorpusKind::picture, encode(bgr, ".bmp"), ""},
          {"small_" + s + ".tiff", CorpusKind::picture, encode(bgr, ".tiff"), ""},
          {"small_" + s + ".webp", CorpusKind::picture, encode(bgra, ".webp"), ""},
          {"small_" + s + ".ppm", CorpusKind::picture, encode(bgr, ".ppm"), ""},
          {"small_" + s + ".pgm", CorpusKind::picture, encode(grey, ".pgm"), ""},
          {"small_" + s + ".gif", CorpusKind::picture, encode_gif({bgr}), ""},
          {"small_" + s + ".heic", CorpusKind::picture, encode_heif(bgr, false), ""},
          {"small_" + s + "_alpha_turned.heic", CorpusKind::picture, encode_heif(bgra, false, 6), ""},
          {"small_" + s + "_alpha.avif", CorpusKind::picture, encode_heif(bgra, true), ""},
          {"small_" + s + "_turned.jpg", CorpusKind::picture,
           jpeg_with_segment(encode_jpeg(bgr), 0xE1, exif_orientation_block(8)), ""}};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: charanim_fuzz_seeds OUTDIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  std::vector<CorpusFile> pictures = charanim::test::bad_pictures();
  for (const cv::Size size : {cv::Size(48, 40), cv::Size(24, 20)}) {
    const std::vector<CorpusFile> s = small_pictures(size);
    pictures.insert(pictures.end(), s.begin(), s.end());
  }
  charanim::test::write_corpus(out / "image", pictures);

  std::vector<CorpusFile> json = charanim::test::bad_json(/*include_huge=*/false);
  json.push_back({"config_saved.json", CorpusKind::config, charanim::config_to_json({}), "every field"});
  charanim::test::write_corpus(out / "json", json);

  // Pictures the animate fuzzer can get through (≤ 64×64), behind four option prefixes.
  std::vector<CorpusFile> animate;
  for (const CorpusFile& p : small_pictures({48, 40})) {
    for (const std::string prefix : {std::string("\0\0\0\0", 4), std::string("\x01\x13\x47\x80", 4),
                                     std::string("\x26\x2a\x05\x41", 4), std::string("\x13\x08\x11\xc0", 4)}) {
      animate.push_back({std::to_string(animate.size()) + "_" + p.name, CorpusKind::picture, prefix + p.bytes, ""});
    }
  }
  for (const CorpusFile& p : charanim::test::bad_pictures()) {
    if (p.bytes.size() < 4096) animate.push_back({"bad_" + p.name, CorpusKind::picture, std::string(4, '\0') + p.bytes, ""});
  }
  charanim::test::write_corpus(out / "animate", animate);
  std::printf("seeds: %zu image, %zu json, %zu animate in %s\n", pictures.size(), json.size(),
              animate.size(), out.c_str());
  return 0;
}
