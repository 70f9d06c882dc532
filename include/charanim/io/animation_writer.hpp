#pragma once
// Animation writers. Frames are pushed one at a time (streaming): no writer holds the whole
// animation, so memory does not grow with the frame count. Output goes to temporary files that
// are renamed into place by finish(); a writer destroyed before finish() leaves nothing behind.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace charanim {

enum class OutputFormat { gif, png };

// "gif" / "png".
std::string to_string(OutputFormat format);
// From a name ("gif") or nullopt.
std::optional<OutputFormat> parse_output_format(const std::string& name);
// From the output path's extension; throws Error(usage) for an unknown one.
OutputFormat format_from_path(const std::filesystem::path& path);

struct AnimationSpec {
  cv::Size size;             // frame size in pixels
  double fps = 12.0;         // frames per second
  int loop_count = 0;        // 0 = loop forever
  bool transparent = false;  // frames carry meaningful alpha
};

struct GifOptions {
  int quality = 90;       // libimagequant target quality, 0–100
  double dithering = 1.0;  // Floyd–Steinberg dithering level, 0 (none) – 1 (full)
  int speed = 4;           // libimagequant speed 1 (best) – 10 (fastest)
  std::optional<std::string> validate() const;
};

struct WriterOptions {
  GifOptions gif;
  std::optional<std::string> validate() const;
};

class AnimationWriter {
 public:
  virtual ~AnimationWriter() = default;
  // Adds one frame, CV_8UC4 BGRA of spec().size.
  virtual void push(const cv::Mat& bgra) = 0;
  // Completes the output and moves it into place.
  virtual void finish() = 0;
  // Files written by finish() (one for containers, one per frame for PNG).
  virtual std::vector<std::filesystem::path> outputs() const = 0;
};

// Opens a writer for `path` in `format`. Throws Error(input) when the folder is missing or not
// writable.
std::unique_ptr<AnimationWriter> open_animation_writer(const std::filesystem::path& path,
                                                       OutputFormat format,
                                                       const AnimationSpec& spec,
                                                       const WriterOptions& options = {});

// The file name of frame `index` for PNG frame output: OUT.png → OUT-000.png.
std::filesystem::path png_frame_path(const std::filesystem::path& path, int index);

}  // namespace charanim
