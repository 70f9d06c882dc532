#include "charanim/io/animation_writer.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/gif_writer.hpp"
#include "charanim/io/mp4_writer.hpp"
#include "charanim/io/png_frames_writer.hpp"
#include "charanim/io/sprite_sheet_writer.hpp"
#include "charanim/io/webp_writer.hpp"

namespace charanim {
namespace fs = std::filesystem;

std::string to_string(GifPalette palette) { return enum_name(palette); }

std::optional<GifPalette> parse_gif_palette(const std::string& name) {
  return enum_from_name<GifPalette>(name);
}

std::optional<std::string> GifOptions::validate() const {
  return check_range("gif dithering", dithering, 0.0, 1.0);
}

std::optional<std::string> WebpOptions::validate() const {
  return check_range("webp method", method, 0, 6);
}

std::optional<std::string> Mp4Options::validate() const {
  static const char* const presets[] = {"ultrafast", "superfast", "veryfast", "faster", "fast",
                                        "medium",    "slow",      "slower",   "veryslow"};
  for (const char* p : presets)
    if (preset == p) return std::nullopt;
  return "mp4 preset must be one of ultrafast … veryslow (libx264), got '" + preset + "'";
}

std::optional<std::string> WriterOptions::validate() const {
  if (quality != -1) {
    if (auto p = check_range("quality", quality, 0, 100)) return p;
  }
  return first_problem({gif.validate(), webp.validate(), mp4.validate()});
}

std::string to_string(OutputFormat format) { return enum_name(format); }

std::string extension_of(OutputFormat format) { return std::string(".").append(enum_name(format)); }

std::optional<OutputFormat> parse_output_format(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!n.empty() && n[0] == '.') n.erase(0, 1);
  return enum_from_name<OutputFormat>(n);
}

OutputFormat format_from_path(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (std::optional<OutputFormat> f = parse_output_format(ext); f && *f != OutputFormat::null) {
    return *f;
  }
  throw Error(ErrorCode::usage, "cannot tell the output format of '" + path.string() +
                                    "': use a .gif, .webp, .mp4 or .png name, or --format");
}

fs::path png_frame_path(const fs::path& path, int index) {
  char number[16];
  std::snprintf(number, sizeof number, "-%03d", index);
  fs::path out = path;
  out.replace_filename(path.stem().string() + number + ".png");
  return out;
}

namespace {

// Renders and discards: counts the frames and writes nothing.
class NullWriter final : public AnimationWriter {
 public:
  explicit NullWriter(const AnimationSpec& spec) : spec_(spec) {}
  void push(const cv::Mat& bgra) override {
    CHARANIM_ASSERT(bgra.type() == CV_8UC4 && bgra.size() == spec_.size);
  }
  void finish() override {}
  std::vector<fs::path> outputs() const override { return {}; }

 private:
  AnimationSpec spec_;
};

// Sends every frame to two writers (the animation and its sprite sheet).
class TeeWriter final : public AnimationWriter {
 public:
  TeeWriter(std::unique_ptr<AnimationWriter> first, std::unique_ptr<AnimationWriter> second)
      : first_(std::move(first)), second_(std::move(second)) {}
  void add_palette_sample(const cv::Mat& bgra) override {
    first_->add_palette_sample(bgra);
    second_->add_palette_sample(bgra);
  }
  void push(const cv::Mat& bgra) override {
    first_->push(bgra);
    second_->push(bgra);
  }
  void finish() override {
    first_->finish();
    second_->finish();
  }
  std::vector<fs::path> outputs() const override {
    std::vector<fs::path> out = first_->outputs();
    for (fs::path& p : second_->outputs()) out.push_back(std::move(p));
    return out;
  }

 private:
  std::unique_ptr<AnimationWriter> first_, second_;
};

std::unique_ptr<AnimationWriter> open_one(const fs::path& path, OutputFormat format,
                                          const AnimationSpec& spec, const WriterOptions& options) {
  switch (format) {
    case OutputFormat::gif: return std::make_unique<GifWriter>(path, spec, options.gif, options.quality);
    case OutputFormat::webp:
      return std::make_unique<WebpWriter>(path, spec, options.webp, options.quality);
    case OutputFormat::mp4: return std::make_unique<Mp4Writer>(path, spec, options.mp4, options.quality);
    case OutputFormat::png: return std::make_unique<PngFramesWriter>(path, spec);
    case OutputFormat::null: return std::make_unique<NullWriter>(spec);
  }
  CHARANIM_ASSERT(false);
  return nullptr;
}

}  // namespace

std::unique_ptr<AnimationWriter> open_animation_writer(const fs::path& path, OutputFormat format,
                                                       const AnimationSpec& spec,
                                                       const WriterOptions& options) {
  ensure_valid(options);
  CHARANIM_ASSERT(spec.size.width > 0 && spec.size.height > 0 && spec.fps > 0);
  std::unique_ptr<AnimationWriter> writer = open_one(path, format, spec, options);
  if (options.sprite_sheet.empty()) return writer;
  return std::make_unique<TeeWriter>(
      std::move(writer), std::make_unique<SpriteSheetWriter>(options.sprite_sheet, spec));
}

}  // namespace charanim
