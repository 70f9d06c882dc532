#include "charanim/pipeline/memory_budget.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/sprite_sheet_writer.hpp"
#include "charanim/pipeline/animate.hpp"

namespace charanim {
namespace fs = std::filesystem;

namespace {

constexpr std::int64_t kMiB = std::int64_t{1} << 20;

// Peak resident size as measured by scripts/measure_rss.sh, rounded up: a base plus bytes per
// pixel, independent of the frame count.
constexpr std::int64_t kBaseBytes = 96 * kMiB;
constexpr std::int64_t kBytesPerPixel = 112;
// libx264 keeps its look-ahead and reference frames (medium preset: 40 + a few), rounded up.
constexpr std::int64_t kMp4BytesPerPixelPerFrame = 4;
constexpr int kMp4BufferedFrames = 60;

std::optional<std::int64_t> read_number(const fs::path& path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word) || word == "max") return std::nullopt;
  try {
    return std::stoll(word);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// MemAvailable from /proc/meminfo, in bytes.
std::optional<std::int64_t> mem_available() {
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line)) {
    long long kb = 0;
    if (std::sscanf(line.c_str(), "MemAvailable: %lld kB", &kb) == 1) return kb * 1024;
  }
  return std::nullopt;
}

// The limit of this process's control group minus its usage, in bytes.
std::optional<std::int64_t> cgroup_headroom() {
  // cgroup v2: /proc/self/cgroup has "0::/path".
  std::ifstream in("/proc/self/cgroup");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("0::", 0) != 0) continue;
    std::string relative = line.substr(3);
    if (!relative.empty() && relative.front() == '/') relative.erase(0, 1);
    const fs::path group = fs::path("/sys/fs/cgroup") / relative;
    const auto limit = read_number(group / "memory.max");
    const auto used = read_number(group / "memory.current");
    if (limit && used) return std::max<std::int64_t>(0, *limit - *used);
  }
  // cgroup v1 (the limit is a huge number when unset).
  const auto limit = read_number("/sys/fs/cgroup/memory/memory.limit_in_bytes");
  const auto used = read_number("/sys/fs/cgroup/memory/memory.usage_in_bytes");
  if (limit && used && *limit < (std::int64_t{1} << 60)) return std::max<std::int64_t>(0, *limit - *used);
  return std::nullopt;
}

std::string mib(std::int64_t bytes) {
  std::ostringstream s;
  if (bytes >= 10 * 1024 * kMiB) {
    s.precision(3);
    s << static_cast<double>(bytes) / (1024.0 * kMiB) << " GiB";
  } else {
    s << (bytes + kMiB - 1) / kMiB << " MiB";
  }
  return s.str();
}

}  // namespace

std::optional<std::string> MemoryOptions::validate() const {
  return check_range<std::int64_t>("max_memory (MiB)", max_mb, 0, std::int64_t{1} << 40);
}

std::int64_t estimate_animate_bytes(cv::Size size, const AnimateOptions& options,
                                    const fs::path& output) {
  const std::int64_t pixels = std::int64_t{size.width} * size.height;
  std::int64_t bytes = kBaseBytes + kBytesPerPixel * pixels;
  const int frames = options.schedule.frames;
  const bool transparent = parse_plate(options.background.plate).kind == PlateKind::transparent;
  if (!options.writer.sprite_sheet.empty()) {
    // The sheet is streamed one row of cells at a time: a strip of `columns` frames.
    const SpriteSheetLayout layout = sprite_sheet_layout(frames, size);
    bytes += std::int64_t{layout.columns} * pixels * (transparent ? 4 : 3);
  }
  const std::optional<OutputFormat> format =
      options.format ? options.format : parse_output_format(output.extension().string());
  if (format == OutputFormat::mp4) {
    bytes += kMp4BytesPerPixelPerFrame * pixels * std::min(frames, kMp4BufferedFrames);
  }
  return bytes;
}

std::optional<std::int64_t> available_memory_bytes() {
  const auto a = mem_available(), b = cgroup_headroom();
  if (a && b) return std::min(*a, *b);
  return a ? a : b;
}

void check_memory_budget(const fs::path& input, const fs::path& output, cv::Size size,
                         const AnimateOptions& options, std::int64_t kept_frame_bytes) {
  ensure_valid(options.memory);
  const std::int64_t needed = estimate_animate_bytes(size, options, output) + kept_frame_bytes;
  const bool given = options.memory.max_mb > 0;
  const std::optional<std::int64_t> budget =
      given ? std::optional<std::int64_t>(options.memory.max_mb * kMiB) : available_memory_bytes();
  if (!budget || needed <= *budget) return;
  throw Error(ErrorCode::input,
              "'" + input.string() + "' (" + std::to_string(size.width) + "x" +
                  std::to_string(size.height) + ") needs about " + mib(needed) +
                  " of memory to animate, more than the " + mib(*budget) +
                  (given ? " allowed by --max-memory" : " available (see --max-memory)") +
                  "; use a smaller picture" +
                  (options.writer.sprite_sheet.empty() ? "" : " or fewer frames in the sprite sheet") +
                  (kept_frame_bytes > 0 ? " or fewer frames" : ""));
}

}  // namespace charanim
