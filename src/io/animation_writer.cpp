#include "charanim/io/animation_writer.hpp"

#include <algorithm>
#include <cctype>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/gif_writer.hpp"
#include "charanim/io/png_frames_writer.hpp"

namespace charanim {
namespace fs = std::filesystem;

std::optional<std::string> GifOptions::validate() const {
  return first_problem({check_range("gif quality", quality, 0, 100),
                        check_range("gif dithering", dithering, 0.0, 1.0),
                        check_range("gif speed", speed, 1, 10)});
}

std::optional<std::string> WriterOptions::validate() const { return gif.validate(); }

std::string to_string(OutputFormat format) {
  switch (format) {
    case OutputFormat::gif: return "gif";
    case OutputFormat::png: return "png";
  }
  return "unknown";
}

std::optional<OutputFormat> parse_output_format(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!n.empty() && n[0] == '.') n.erase(0, 1);
  if (n == "gif") return OutputFormat::gif;
  if (n == "png") return OutputFormat::png;
  return std::nullopt;
}

OutputFormat format_from_path(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (std::optional<OutputFormat> f = parse_output_format(ext)) return *f;
  throw Error(ErrorCode::usage, "cannot tell the output format of '" + path.string() +
                                    "': use a .gif or .png name");
}

fs::path png_frame_path(const fs::path& path, int index) {
  char number[16];
  std::snprintf(number, sizeof number, "-%03d", index);
  fs::path out = path;
  out.replace_filename(path.stem().string() + number + ".png");
  return out;
}

std::unique_ptr<AnimationWriter> open_animation_writer(const fs::path& path, OutputFormat format,
                                                       const AnimationSpec& spec,
                                                       const WriterOptions& options) {
  ensure_valid(options);
  CHARANIM_ASSERT(spec.size.width > 0 && spec.size.height > 0 && spec.fps > 0);
  switch (format) {
    case OutputFormat::gif: return std::make_unique<GifWriter>(path, spec, options.gif);
    case OutputFormat::png: return std::make_unique<PngFramesWriter>(path, spec);
  }
  CHARANIM_ASSERT(false);
  return nullptr;
}

}  // namespace charanim
