#pragma once
// User handles for handle-driven posing: a JSON list [{"from": [x, y], "to": [x, y]}, …] in the
// picture's pixels (--handles FILE.json). A handle may name a face landmark instead of its
// starting point, {"landmark": 48, "to": [x, y]}: label 48 (0–67, the 68-point layout of
// face/landmarks.hpp) of the picture's face.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "charanim/face/landmarks.hpp"

namespace charanim {

inline constexpr std::size_t kMaxHandles = 10000;  // parse_handles() refuses more by default

struct Handle {
  Eigen::Vector2d from = Eigen::Vector2d::Zero();  // a point of key pose A
  Eigen::Vector2d to = Eigen::Vector2d::Zero();    // where it goes in key pose B
};

// Parses handles from JSON text; `name` is used in messages. A landmark handle starts at
// `face`'s landmark of that label. Throws Error(input) naming the line of a syntax error, or the
// handle and the reason for a bad entry (not two numbers, not finite, outside an image of
// `image_size`, none at all, more than `max_handles`; a landmark handle without a face, or a
// label that is not a whole number 0–67).
std::vector<Handle> parse_handles(const std::string& text, const std::string& name,
                                  cv::Size image_size, std::size_t max_handles = kMaxHandles,
                                  const std::optional<Face>& face = std::nullopt);

// Reads and parses a handles file; landmark handles start at `face`'s landmarks. Throws
// Error(input).
std::vector<Handle> read_handles(const std::filesystem::path& path, cv::Size image_size,
                                 const std::optional<Face>& face = std::nullopt);

}  // namespace charanim
