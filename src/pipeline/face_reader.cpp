#include "charanim/pipeline/face_reader.hpp"

#include "charanim/core/error.hpp"

namespace charanim {

void FaceReader::start() {
  if (!model_.valid() && options_.model_path != kNoFaceModel)
    model_ = preload_face_model(options_.model_path);
}

std::vector<Face> FaceReader::read(const cv::Mat& bgr) {
  if (!model_.valid()) return {};
  tried_ = true;
  FaceModelHandle model;
  try {
    model = model_.get();
  } catch (const Error& e) {
    problem_ = e.what();
    return {};
  }
  return detect_faces(bgr, *model, options_);
}

FaceBoxes FaceReader::boxes_of(const cv::Mat& bgr) {
  return [this, bgr] {
    if (!kept_) kept_ = read(bgr);
    std::vector<cv::Rect2d> boxes;
    for (const Face& f : *kept_) boxes.push_back(f.box);
    return boxes;
  };
}

const std::vector<Face>& FaceReader::faces(const cv::Mat& bgr) {
  if (!kept_) kept_ = read(bgr);
  return *kept_;
}

}  // namespace charanim
