#pragma once
// True optical flows in the KITTI 16-bit PNG format: per pixel
// value = (raw − 32768) / 64 px, R = dx, G = dy, B = valid (OpenCV reads them as B, G, R).

#include <filesystem>
#include <optional>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

struct KittiFlow {
  cv::Mat raw;  // CV_16UC3 as read

  // The true displacement at pixel (x, y), or nullopt where it is not valid.
  std::optional<cv::Vec2d> at(int x, int y) const {
    if (x < 0 || y < 0 || x >= raw.cols || y >= raw.rows) return std::nullopt;
    const cv::Vec3w v = raw.at<cv::Vec3w>(y, x);
    if (v[0] == 0) return std::nullopt;
    return cv::Vec2d((v[2] - 32768.0) / 64.0, (v[1] - 32768.0) / 64.0);
  }
};

// Reads a KITTI flow PNG. Throws Error(input) when it cannot be read or is not 16-bit, 3 channels.
inline KittiFlow read_kitti_flow(const std::filesystem::path& path) {
  KittiFlow flow{cv::imread(path.string(), cv::IMREAD_UNCHANGED)};
  if (flow.raw.empty()) throw Error(ErrorCode::input, "cannot read the flow '" + path.string() + "'");
  if (flow.raw.type() != CV_16UC3) {
    throw Error(ErrorCode::input, "'" + path.string() + "' is not a KITTI flow (16-bit PNG, 3 channels)");
  }
  return flow;
}

}  // namespace charanim
