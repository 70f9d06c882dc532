#pragma once
// Numbered PNG frames, OUT-000.png, OUT-001.png, …: BGRA when the animation is transparent,
// BGR otherwise. Every frame goes to a temporary file; finish() renames them all into place.

#include <filesystem>
#include <vector>

#include "charanim/io/animation_writer.hpp"
#include "charanim/io/atomic_file.hpp"

namespace charanim {

class PngFramesWriter final : public AnimationWriter {
 public:
  PngFramesWriter(std::filesystem::path path, const AnimationSpec& spec);
  void push(const cv::Mat& bgra) override;
  void finish() override;
  std::vector<std::filesystem::path> outputs() const override;

 private:
  std::filesystem::path path_;
  AnimationSpec spec_;
  std::vector<AtomicFile> frames_;
};

}  // namespace charanim
