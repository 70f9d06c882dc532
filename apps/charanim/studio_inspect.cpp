#include "studio_inspect.hpp"

#include <cmath>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

namespace charanim::cli {
namespace {

using nlohmann::json;

// Outlines are simplified to within this many pixels: the page draws them, it measures nothing.
constexpr double kOutlineTolerance = 1.0;

json box_json(const cv::Rect& r) { return json::array({r.x, r.y, r.width, r.height}); }

// The outer outlines of `mask` ≥ 128, as polygons.
json outline_json(const cv::Mat& mask) {
  json polygons = json::array();
  if (mask.empty()) return polygons;
  std::vector<std::vector<cv::Point>> outlines;
  cv::findContours(mask >= 128, outlines, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  for (const std::vector<cv::Point>& outline : outlines) {
    std::vector<cv::Point> simple;
    cv::approxPolyDP(outline, simple, kOutlineTolerance, true);
    if (simple.size() < 3) continue;
    json polygon = json::array();
    for (const cv::Point& p : simple) polygon.push_back({p.x, p.y});
    polygons.push_back(std::move(polygon));
  }
  return polygons;
}

json face_json(const std::optional<Face>& face) {
  if (!face) return nullptr;
  json points = json::array();
  for (const Eigen::Vector2d& p : face->landmarks) points.push_back({p.x(), p.y()});
  return {{"box", box_json(cv::Rect(face->box))},
          {"landmarks", std::move(points)},
          {"score", face->score}};
}

json part_json(const MovingPart& part) {
  json j = {{"kind", part.kind},
            {"reason", part.reason},
            {"detector", enum_name(part.detector)},
            {"box", box_json(part.box)},
            {"outline", outline_json(part.mask)}};
  j["axis"] = part.axis ? json(*part.axis) : json(nullptr);
  return j;
}

}  // namespace

std::string inspect_json(const Preparation& prep) {
  const json j = {
      {"width", prep.image.bgr.cols},
      {"height", prep.image.bgr.rows},
      {"matte",
       {{"source", prep.matte.source},
        {"box", box_json(prep.matte.box)},
        {"outline", outline_json(prep.matte.alpha)}}},
      {"part", part_json(prep.poses.part)},
      {"face", face_json(prep.poses.face_a)},
      {"anchors", prep.anchors.size()},
  };
  return j.dump();
}

}  // namespace charanim::cli
