#pragma once
// Animation writers. Frames are pushed one at a time (streaming): no writer holds the whole
// animation, so memory does not grow with the frame count. Output goes to temporary files that
// are renamed into place by finish(); a writer destroyed before finish() leaves nothing behind.
//
//   gif   giflib + libimagequant: global or per-frame palettes, dithering, binary transparency,
//         unchanged pixels left transparent and frames cropped to what changed
//   webp  animated WebP, lossless (default) or lossy (quality), full 8-bit alpha
//   mp4   H.264 (libx264 through libavformat/libavcodec), yuv420p, no alpha
//   png   numbered frames OUT-000.png, OUT-001.png, … (BGRA when transparent)
//   null  renders and discards (for timing and for --report alone)
// Any of them can also write a PNG sprite sheet plus a JSON of frame rectangles.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "charanim/core/enum_names.hpp"

namespace charanim {

enum class OutputFormat { gif, webp, mp4, png, null };
CHARANIM_ENUM_NAMES(OutputFormat, {OutputFormat::gif, "gif"}, {OutputFormat::webp, "webp"},
                    {OutputFormat::mp4, "mp4"}, {OutputFormat::png, "png"},
                    {OutputFormat::null, "null"});

// "gif" / "webp" / "mp4" / "png" / "null".
std::string to_string(OutputFormat format);
// From a name ("gif", ".GIF") or nullopt.
std::optional<OutputFormat> parse_output_format(const std::string& name);
// From the output path's extension; throws Error(usage) for an unknown one.
OutputFormat format_from_path(const std::filesystem::path& path);
// The file extension of a format, with the dot (".gif"); ".null" for null.
std::string extension_of(OutputFormat format);

struct AnimationSpec {
  cv::Size size;             // frame size in pixels
  double fps = 12.0;         // frames per second
  int loop_count = 0;        // times the file plays: 0 = forever, 1 = once, n = n times
  bool transparent = false;  // frames carry meaningful (straight) alpha
  int frames = 0;            // frames that will be pushed (0 = unknown; the sprite sheet needs it)
};

enum class GifPalette {
  global,     // one palette for the whole file, from the palette samples (or the first frame)
  per_frame,  // a palette for each frame's changed area
};
CHARANIM_ENUM_NAMES(GifPalette, {GifPalette::global, "global"},
                    {GifPalette::per_frame, "per-frame"});
std::string to_string(GifPalette palette);
std::optional<GifPalette> parse_gif_palette(const std::string& name);

struct GifOptions {
  GifPalette palette = GifPalette::global;  // global or per-frame palettes
  double dithering = 1.0;  // Floyd–Steinberg dithering level, 0 (none) – 1 (full)
  std::optional<std::string> validate() const;
};

struct WebpOptions {
  int method = 4;  // libwebp effort 0 (fastest) – 6 (smallest)
  std::optional<std::string> validate() const;
};

struct Mp4Options {
  std::string preset = "medium";  // libx264 preset (ultrafast … veryslow)
  std::optional<std::string> validate() const;
};

struct WriterOptions {
  int quality = -1;          // 0–100, −1 = each format's default: GIF libimagequant quality 90,
                             // WebP lossless, MP4 CRF 18; given: GIF/WebP-lossy quality Q,
                             // MP4 CRF round(51 × (100 − Q) / 100)
  GifOptions gif;            // GIF palette and dithering
  WebpOptions webp;          // WebP effort
  Mp4Options mp4;            // H.264 preset
  std::string sprite_sheet;  // also write a PNG sprite sheet here (+ .json); empty = none
  std::optional<std::string> validate() const;
};

class AnimationWriter {
 public:
  virtual ~AnimationWriter() = default;
  // Optional, before the first push: a frame typical of the animation, for writers that choose
  // colours for the whole file (GIF global palette). Not written.
  virtual void add_palette_sample(const cv::Mat& /*bgra*/) {}
  // Adds one frame, CV_8UC4 BGRA (straight alpha) of spec().size.
  virtual void push(const cv::Mat& bgra) = 0;
  // Completes the output and moves it into place.
  virtual void finish() = 0;
  // Files written by finish() (one for containers, one per frame for PNG, none for null).
  virtual std::vector<std::filesystem::path> outputs() const = 0;
};

// Opens a writer for `path` in `format` (plus a sprite-sheet writer when
// options.sprite_sheet is set). Throws Error(input) when the folder is missing or not writable,
// Error(usage) for options the format cannot honour (alpha in MP4).
std::unique_ptr<AnimationWriter> open_animation_writer(const std::filesystem::path& path,
                                                       OutputFormat format,
                                                       const AnimationSpec& spec,
                                                       const WriterOptions& options = {});

// The file name of frame `index` for PNG frame output: OUT.png → OUT-000.png.
std::filesystem::path png_frame_path(const std::filesystem::path& path, int index);

}  // namespace charanim
