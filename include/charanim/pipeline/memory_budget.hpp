#pragma once
// Memory budget of an animate job: an estimate of its peak memory, made as soon as the picture's
// size is known, against the memory the machine has available. A job that would not fit is
// refused with one clear line (Error(input), exit 3) instead of being started and swapping or
// being killed half-way.
//
// The estimate is a model fitted to measured peaks (peak RSS by /usr/bin/time -v, Release build,
// pictures of 0.3–4.7 MP, mirror and second-pose modes, every format): it is simplified — a
// straight line in the pixel count plus the buffers that grow with options (the sprite sheet's
// strip of frames, H.264's look-ahead) — and errs on the high side.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace charanim {

struct AnimateOptions;

struct MemoryOptions {
  std::int64_t max_mb = 0;  // refuse a job whose estimated peak is over this many MiB;
                            // 0 = the memory available when the job starts (see below)
  std::optional<std::string> validate() const;
};

// Estimated peak memory in bytes of animating a picture of `size` with `options` into `output`
// (its extension gives the format when options.format is not set).
std::int64_t estimate_animate_bytes(cv::Size size, const AnimateOptions& options,
                                    const std::filesystem::path& output = {});

// The memory available now, in bytes: the smaller of MemAvailable (/proc/meminfo) and the
// control group's limit minus its usage (cgroup v2 memory.max, or v1 memory.limit_in_bytes);
// nullopt when neither can be read.
std::optional<std::int64_t> available_memory_bytes();

// Throws Error(input) naming `input` when estimate_animate_bytes() plus `kept_frame_bytes` (the
// frames a caller keeps in memory) is over the budget: options.memory.max_mb when set, else
// available_memory_bytes() (no check when unknown). Throws Error(usage) for invalid
// options.memory.
void check_memory_budget(const std::filesystem::path& input, const std::filesystem::path& output,
                         cv::Size size, const AnimateOptions& options,
                         std::int64_t kept_frame_bytes = 0);

}  // namespace charanim
