#include "charanim/io/webp_writer.hpp"

#include <webp/encode.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

namespace {

constexpr long kVp8xFlagsOffset = 20;  // "RIFF" size "WEBP" "VP8X" size → flags byte
constexpr std::uint8_t kFlagAnimation = 0x02;
constexpr std::uint8_t kFlagAlpha = 0x10;

void put24(std::uint8_t* p, unsigned v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>((v >> 8) & 0xFF);
  p[2] = static_cast<std::uint8_t>((v >> 16) & 0xFF);
}

void put32(std::uint8_t* p, unsigned v) {
  put24(p, v);
  p[3] = static_cast<std::uint8_t>((v >> 24) & 0xFF);
}

unsigned get32(const std::uint8_t* p) {
  return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<unsigned>(p[3]) << 24);
}

// The frame chunks (ALPH + VP8, or VP8L) of a still WebP file: everything after its RIFF header
// except the VP8X chunk.
std::vector<std::uint8_t> frame_chunks(const std::uint8_t* data, std::size_t size) {
  CHARANIM_ASSERT(size >= 12 && std::memcmp(data, "RIFF", 4) == 0 && std::memcmp(data + 8, "WEBP", 4) == 0);
  std::vector<std::uint8_t> out;
  std::size_t pos = 12;
  while (pos + 8 <= size) {
    const std::size_t payload = get32(data + pos + 4);
    const std::size_t whole = 8 + payload + (payload & 1);
    CHARANIM_ASSERT(pos + whole <= size);
    if (std::memcmp(data + pos, "VP8X", 4) != 0) out.insert(out.end(), data + pos, data + pos + whole);
    pos += whole;
  }
  return out;
}

}  // namespace

WebpWriter::WebpWriter(const std::filesystem::path& path, const AnimationSpec& spec,
                       const WebpOptions& options, int quality)
    : spec_(spec), options_(options), quality_(quality), file_(path) {
  ensure_valid(options_);
  if (spec_.size.width > 16383 || spec_.size.height > 16383) {
    throw Error(ErrorCode::input, "cannot write '" + file_.target().string() +
                                      "': WebP frames are limited to 16383 pixels a side");
  }
  out_ = std::fopen(file_.temp_path().c_str(), "wb");
  if (!out_) throw Error(ErrorCode::input, "cannot write '" + file_.target().string() + "'");
  std::uint8_t header[12 + 18 + 14] = {};
  std::memcpy(header, "RIFF", 4);  // size patched at finish()
  std::memcpy(header + 8, "WEBP", 4);
  std::uint8_t* vp8x = header + 12;
  std::memcpy(vp8x, "VP8X", 4);
  put32(vp8x + 4, 10);
  vp8x[8] = kFlagAnimation;  // alpha flag patched at finish()
  put24(vp8x + 12, static_cast<unsigned>(spec_.size.width - 1));
  put24(vp8x + 15, static_cast<unsigned>(spec_.size.height - 1));
  std::uint8_t* anim = header + 30;
  std::memcpy(anim, "ANIM", 4);
  put32(anim + 4, 6);
  put32(anim + 8, 0);  // background colour: transparent (players mostly ignore it)
  const unsigned loops = static_cast<unsigned>(std::clamp(spec_.loop_count, 0, 65535));
  anim[12] = static_cast<std::uint8_t>(loops & 0xFF);
  anim[13] = static_cast<std::uint8_t>(loops >> 8);
  write(header, sizeof header);
}

WebpWriter::~WebpWriter() {
  if (out_) std::fclose(out_);
}

void WebpWriter::write(const void* data, std::size_t bytes) {
  if (std::fwrite(data, 1, bytes, out_) != bytes) {
    throw Error(ErrorCode::input, "cannot write '" + file_.target().string() + "': disk full?");
  }
}

void WebpWriter::push(const cv::Mat& bgra) {
  CHARANIM_ASSERT(bgra.type() == CV_8UC4 && bgra.size() == spec_.size && out_ != nullptr);
  // The rectangle that changed; ANMF offsets are stored halved, so x and y are made even.
  cv::Rect box(0, 0, bgra.cols, bgra.rows);
  if (!previous_.empty()) {
    cv::Mat diff, changed;
    cv::absdiff(bgra, previous_, diff);
    cv::transform(diff, changed, cv::Matx14f(1, 1, 1, 1));
    box = cv::boundingRect(changed > 0);
    if (box.area() == 0) box = cv::Rect(0, 0, 1, 1);
    const int x0 = box.x & ~1, y0 = box.y & ~1;
    box = cv::Rect(x0, y0, box.x + box.width - x0, box.y + box.height - y0);
  }
  bgra.copyTo(previous_);
  cv::Mat region = bgra(box).clone();
  double min_alpha = 255;
  cv::Mat alpha_channel;
  cv::extractChannel(region, alpha_channel, 3);
  cv::minMaxLoc(alpha_channel, &min_alpha);
  if (min_alpha < 255) has_alpha_ = true;

  WebPConfig config;
  WebPPicture picture;
  if (!WebPConfigInit(&config) || !WebPPictureInit(&picture)) {
    throw Error(ErrorCode::internal, "libwebp version mismatch");
  }
  if (quality_ < 0) {
    config.lossless = 1;
    config.quality = 75;  // for lossless: effort spent on compression
  } else {
    config.quality = static_cast<float>(quality_);
    config.alpha_quality = 100;
  }
  config.method = options_.method;
  config.exact = 0;
  picture.use_argb = config.lossless;
  picture.width = region.cols;
  picture.height = region.rows;
  WebPMemoryWriter memory;
  WebPMemoryWriterInit(&memory);
  picture.writer = WebPMemoryWrite;
  picture.custom_ptr = &memory;
  const bool ok = WebPPictureImportBGRA(&picture, region.data, static_cast<int>(region.step)) &&
                  WebPEncode(&config, &picture);
  const int error = picture.error_code;
  WebPPictureFree(&picture);
  if (!ok) {
    WebPMemoryWriterClear(&memory);
    throw Error(ErrorCode::internal, "libwebp could not encode frame " + std::to_string(frames_) +
                                         " (error " + std::to_string(error) + ")");
  }
  const std::vector<std::uint8_t> chunks = frame_chunks(memory.mem, memory.size);
  WebPMemoryWriterClear(&memory);

  elapsed_ms_ += 1000.0 / spec_.fps;
  const long long duration = std::max(1LL, std::llround(elapsed_ms_) - written_ms_);
  written_ms_ += duration;

  std::uint8_t anmf[8 + 16];
  std::memcpy(anmf, "ANMF", 4);
  put32(anmf + 4, static_cast<unsigned>(16 + chunks.size()));
  put24(anmf + 8, static_cast<unsigned>(box.x / 2));
  put24(anmf + 11, static_cast<unsigned>(box.y / 2));
  put24(anmf + 14, static_cast<unsigned>(box.width - 1));
  put24(anmf + 17, static_cast<unsigned>(box.height - 1));
  put24(anmf + 20, static_cast<unsigned>(std::min(duration, 0xFFFFFFLL)));
  anmf[23] = 0x02;  // do not blend (the rectangle replaces), do not dispose
  write(anmf, sizeof anmf);
  write(chunks.data(), chunks.size());  // every chunk is already padded to an even size
  ++frames_;
}

void WebpWriter::finish() {
  CHARANIM_ASSERT(out_ != nullptr);
  if (frames_ == 0) throw Error(ErrorCode::input, "cannot write '" + file_.target().string() + "': no frames");
  const long size = std::ftell(out_);
  std::uint8_t riff[4];
  put32(riff, static_cast<unsigned>(size - 8));
  const std::uint8_t flags = kFlagAnimation | (has_alpha_ ? kFlagAlpha : 0);
  const bool ok = std::fseek(out_, 4, SEEK_SET) == 0 && std::fwrite(riff, 1, 4, out_) == 4 &&
                  std::fseek(out_, kVp8xFlagsOffset, SEEK_SET) == 0 &&
                  std::fwrite(&flags, 1, 1, out_) == 1;
  const bool closed = std::fclose(out_) == 0;
  out_ = nullptr;
  if (!ok || !closed) throw Error(ErrorCode::input, "cannot write '" + file_.target().string() + "'");
  file_.commit();
}

}  // namespace charanim
