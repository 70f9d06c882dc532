#pragma once
// Animated GIF: giflib writes the container (GIF89a, NETSCAPE2.0 loop extension), libimagequant
// chooses the 255-colour palettes and dithers. Frames stream straight into the file.
//
// Opaque animations: the first frame is written whole; every later frame is cropped to the
// rectangle of pixels whose colour changed since the previous frame, and inside it the pixels
// that did not change are the transparent index (disposal "do not dispose"), so a still
// background costs nothing after the first frame. This is what makes a GIF small.
// Transparent animations (straight alpha): coverage below one half is transparent, the rest
// opaque; every frame is written whole over a cleared canvas (disposal "restore to background").
//
// Palettes: `global` builds one palette from the palette samples (or from the first frame when
// there are none) and writes it as the global colour table; `per_frame` quantises each frame's
// rectangle on its own and writes a local colour table.
//
// Frames are remapped to their palette on a thread of their own, the next frame's rendering
// meanwhile, and written in order: push() returns before its frame is in the file.

#include <filesystem>
#include <memory>

#include "charanim/io/animation_writer.hpp"
#include "charanim/io/atomic_file.hpp"

namespace charanim {

class GifWriter final : public AnimationWriter {
 public:
  // quality: libimagequant target quality 0–100, −1 = 90.
  GifWriter(const std::filesystem::path& path, const AnimationSpec& spec,
            const GifOptions& options, int quality = -1);
  ~GifWriter() override;
  void add_palette_sample(const cv::Mat& bgra) override;
  void push(const cv::Mat& bgra) override;
  void finish() override;
  std::vector<std::filesystem::path> outputs() const override { return {file_.target()}; }

 private:
  struct State;
  void start();  // writes the header once the global palette (if any) is known
  void write_frame(int slot);  // waits for the frame in `slot` (if any) and writes it
  AnimationSpec spec_;
  GifOptions options_;
  AtomicFile file_;
  std::unique_ptr<State> state_;
  int frames_ = 0;
  double elapsed_cs_ = 0;  // exact presentation time so far, in centiseconds
  int written_cs_ = 0;     // sum of the rounded delays written
};

}  // namespace charanim
