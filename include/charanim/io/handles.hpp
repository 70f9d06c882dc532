#pragma once
// User handles for handle-driven posing: a JSON list [{"from": [x, y], "to": [x, y]}, …] in the
// picture's pixels (--handles FILE.json).

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace charanim {

struct Handle {
  Eigen::Vector2d from = Eigen::Vector2d::Zero();  // a point of key pose A
  Eigen::Vector2d to = Eigen::Vector2d::Zero();    // where it goes in key pose B
};

// Parses handles from JSON text; `name` is used in messages. Throws Error(input) naming the
// line of a syntax error, or the handle and the reason for a bad entry (not two numbers, not
// finite, outside an image of `image_size`, none at all, more than `max_handles`).
std::vector<Handle> parse_handles(const std::string& text, const std::string& name,
                                  cv::Size image_size, std::size_t max_handles = 10000);

// Reads and parses a handles file. Throws Error(input).
std::vector<Handle> read_handles(const std::filesystem::path& path, cv::Size image_size);

}  // namespace charanim
