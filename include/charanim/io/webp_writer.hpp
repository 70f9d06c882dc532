#pragma once
// Animated WebP, lossless (default) or lossy, with full 8-bit alpha.
//
// libwebp's WebPAnimEncoder keeps every encoded frame in memory until it assembles the file, so
// memory would grow with the frame count. Instead this writer streams the container itself
// (RIFF "WEBP": VP8X, ANIM, one ANMF chunk per frame; the sizes are patched at finish()) and
// encodes each frame with libwebp's WebPEncode over the rectangle that changed since the
// previous frame, written without blending so it replaces what was there (the same sub-frame
// idea WebPAnimEncoder uses). Frame durations are whole milliseconds with the rounding carried
// over, so the mean rate matches fps.

#include <cstdio>
#include <filesystem>

#include "charanim/io/animation_writer.hpp"
#include "charanim/io/atomic_file.hpp"

namespace charanim {

class WebpWriter final : public AnimationWriter {
 public:
  // quality: −1 = lossless; 0–100 = lossy at that quality (alpha stays lossless).
  WebpWriter(const std::filesystem::path& path, const AnimationSpec& spec,
             const WebpOptions& options, int quality = -1);
  ~WebpWriter() override;
  void push(const cv::Mat& bgra) override;
  void finish() override;
  std::vector<std::filesystem::path> outputs() const override { return {file_.target()}; }

 private:
  void write(const void* data, std::size_t bytes);
  AnimationSpec spec_;
  WebpOptions options_;
  int quality_;
  AtomicFile file_;
  std::FILE* out_ = nullptr;
  cv::Mat previous_;        // previous frame, BGRA
  bool has_alpha_ = false;  // some frame had alpha < 255 (VP8X flag, patched at finish)
  int frames_ = 0;
  double elapsed_ms_ = 0;
  long long written_ms_ = 0;
};

}  // namespace charanim
