#pragma once
// Animated GIF: giflib writes the container (GIF89a, NETSCAPE2.0 loop extension), libimagequant
// chooses each frame's 256-colour palette and dithers. Frames stream straight into the file.

#include <filesystem>
#include <memory>

#include "charanim/io/animation_writer.hpp"
#include "charanim/io/atomic_file.hpp"

namespace charanim {

class GifWriter final : public AnimationWriter {
 public:
  GifWriter(const std::filesystem::path& path, const AnimationSpec& spec,
            const GifOptions& options);
  ~GifWriter() override;
  void push(const cv::Mat& bgra) override;
  void finish() override;
  std::vector<std::filesystem::path> outputs() const override { return {file_.target()}; }

 private:
  struct State;
  AnimationSpec spec_;
  GifOptions options_;
  AtomicFile file_;
  std::unique_ptr<State> state_;
  int frames_ = 0;
  double elapsed_cs_ = 0;  // exact presentation time so far, in centiseconds
  int written_cs_ = 0;     // sum of the rounded delays written
};

}  // namespace charanim
