#pragma once
// MP4 video: H.264 by libx264 through libavcodec, muxed by libavformat, colours converted by
// libswscale to yuv420p (BT.709, limited range) — what common players and browsers play.
// yuv420p needs even dimensions: an odd last column or row is duplicated (the video is at most
// one pixel wider / taller than the frames). Quality is a constant rate factor (CRF, 18 by
// default: visually near-lossless). MP4 has no alpha and no loop flag: a transparent
// animation is refused (Error usage), and players loop at their own discretion.
// The moov atom is moved to the front at finish() ("faststart") so the file streams on the web.

#include <filesystem>
#include <memory>

#include "charanim/io/animation_writer.hpp"
#include "charanim/io/atomic_file.hpp"

namespace charanim {

class Mp4Writer final : public AnimationWriter {
 public:
  // quality: −1 = CRF 18; 0–100 = CRF round(51 × (100 − quality) / 100).
  Mp4Writer(const std::filesystem::path& path, const AnimationSpec& spec,
            const Mp4Options& options, int quality = -1);
  ~Mp4Writer() override;
  void push(const cv::Mat& bgra) override;
  void finish() override;
  std::vector<std::filesystem::path> outputs() const override { return {file_.target()}; }

  // The CRF used for a WriterOptions::quality.
  static int crf_for_quality(int quality);

 private:
  struct State;
  void drain(bool flushing);
  AnimationSpec spec_;
  AtomicFile file_;
  std::unique_ptr<State> state_;
  long long frames_ = 0;
};

}  // namespace charanim
