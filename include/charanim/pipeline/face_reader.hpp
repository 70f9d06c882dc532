#pragma once
// dlib's faces for the pipeline: the model is read on a thread of its own from start() on, so
// that it loads while the picture is decoded and the character extracted; the faces of a
// picture are read when first asked for (never started: no faces). A model that cannot be read is no failure:
// no faces, and problem() says why, so that the cascades take over and the report says so.
// The model path "none" reads no model and no face (no warning either). A reader is for one
// picture (it keeps that picture's faces); a second picture gets a reader of its own, which
// shares the model (load_face_model reads a path once per process).

#include <future>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "charanim/extract/extract.hpp"
#include "charanim/face/landmarks.hpp"

namespace charanim {

inline constexpr const char* kNoFaceModel = "none";

class FaceReader {
 public:
  explicit FaceReader(FaceOptions options) : options_(std::move(options)) {}

  // Starts reading options.model_path on a thread of its own (once; not for "none").
  void start();

  // The faces of `bgr` (waits for the model), best first; empty without a model.
  std::vector<Face> read(const cv::Mat& bgr);

  // The faces of `bgr` as FaceBoxes for extract_character(), read once, kept for faces().
  FaceBoxes boxes_of(const cv::Mat& bgr);
  // The faces boxes_of() read, or read() now if it was never asked.
  const std::vector<Face>& faces(const cv::Mat& bgr);

  bool tried() const { return tried_; }                 // a model was asked for
  const std::string& problem() const { return problem_; }  // why none was read; empty if it was

 private:
  FaceOptions options_;
  std::shared_future<FaceModelHandle> model_;
  std::string problem_;
  bool tried_ = false;
  std::optional<std::vector<Face>> kept_;  // the faces of boxes_of()'s picture
};

}  // namespace charanim
