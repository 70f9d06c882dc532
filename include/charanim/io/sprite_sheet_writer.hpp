#pragma once
// A PNG sprite sheet for game engines: the frames in a grid (row-major, ⌈√n⌉ columns), plus
// SHEET.json beside it with every frame's rectangle and duration.
//
// The sheet streams too: libpng writes it a grid row at a time, so the writer holds one row of
// frames (⌈√n⌉ of them), not the sheet. RGBA when the animation is transparent, else RGB; empty
// cells at the end are transparent (RGBA) or black (RGB). The frame count must be known up
// front (AnimationSpec::frames).

#include <cstdio>
#include <filesystem>
#include <memory>

#include "charanim/io/animation_writer.hpp"
#include "charanim/io/atomic_file.hpp"

namespace charanim {

struct SpriteSheetLayout {
  int columns = 0;
  int rows = 0;
  cv::Size sheet;  // pixels
};

// The grid for `frames` frames of `frame` size.
SpriteSheetLayout sprite_sheet_layout(int frames, cv::Size frame);

// SHEET.png → SHEET.json.
std::filesystem::path sprite_sheet_json_path(const std::filesystem::path& sheet);

class SpriteSheetWriter final : public AnimationWriter {
 public:
  SpriteSheetWriter(const std::filesystem::path& path, const AnimationSpec& spec);
  ~SpriteSheetWriter() override;
  void push(const cv::Mat& bgra) override;
  void finish() override;
  std::vector<std::filesystem::path> outputs() const override;

 private:
  struct Png;
  void flush_strip();
  AnimationSpec spec_;
  SpriteSheetLayout layout_;
  AtomicFile file_;
  AtomicFile json_;
  std::unique_ptr<Png> png_;
  cv::Mat strip_;  // one grid row, BGR or BGRA
  int frames_ = 0;
  int strips_written_ = 0;
};

}  // namespace charanim
