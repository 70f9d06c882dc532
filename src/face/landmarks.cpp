#include "charanim/face/landmarks.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_processing/shape_predictor.h>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> FaceOptions::validate() const {
  if (model_path.empty()) return std::string("face.model_path must not be empty");
  // dlib's frontal detector scans an 80 × 80 window: a smaller copy holds no face.
  return first_problem({check_range("face.detector_max_side", detector_max_side, 80, 1 << 15),
                        check_range("face.upsample_steps", upsample_steps, 0, 4),
                        check_range("face.upsample_max_side", upsample_max_side, 80, 1 << 15),
                        check_range("face.min_score", min_score, -10.0, 10.0)});
}

class FaceModel {
 public:
  dlib::frontal_face_detector detector;  // copied per call: its operator() is not const
  dlib::shape_predictor predictor;       // const evaluation, shared by every thread
};

namespace {

using GreyImage = dlib::array2d<unsigned char>;

[[noreturn]] void throw_unreadable(const std::string& path, const std::string& why) {
  throw Error(ErrorCode::input, "cannot read face model '" + path + "': " + why);
}

FaceModelHandle read_face_model(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw_unreadable(path,
                     std::filesystem::exists(path, ec) ? "not a regular file" : "no such file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_unreadable(path, std::strerror(errno));
  auto model = std::make_shared<FaceModel>();
  try {
    dlib::deserialize(model->predictor, in);
  } catch (const dlib::serialization_error& e) {
    throw_unreadable(path, std::string("not a dlib shape predictor (") + e.what() + ")");
  } catch (const std::bad_alloc&) {
    throw_unreadable(path, "not a dlib shape predictor (implausible sizes)");
  }
  if (model->predictor.num_parts() != kFaceLandmarks) {
    throw_unreadable(path, "a shape predictor of " + std::to_string(model->predictor.num_parts()) +
                               " points, not 68");
  }
  model->detector = dlib::get_frontal_face_detector();
  return model;
}

// The process's models by path. A read in progress is a future that later callers wait on.
struct ModelCache {
  std::mutex mutex;
  std::map<std::string, std::shared_future<FaceModelHandle>> models;
};

// Never destroyed: a preload still reading when the process exits must not find it gone.
ModelCache& model_cache() {
  static ModelCache* cache = new ModelCache;
  return *cache;
}

GreyImage to_dlib(const cv::Mat& grey) {
  GreyImage image(grey.rows, grey.cols);
  for (int r = 0; r < grey.rows; ++r) {
    std::memcpy(&image[r][0], grey.ptr<unsigned char>(r), static_cast<std::size_t>(grey.cols));
  }
  return image;
}

cv::Mat to_grey(const cv::Mat& picture) {
  if (picture.depth() != CV_8U ||
      (picture.channels() != 1 && picture.channels() != 3 && picture.channels() != 4)) {
    throw Error(ErrorCode::usage, "detect_faces: expected an 8-bit grey, BGR or BGRA picture");
  }
  if (picture.channels() == 1) return picture;
  cv::Mat grey;
  cv::cvtColor(picture, grey, picture.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  return grey;
}

struct Detection {
  cv::Rect2d box;  // in the picture's pixels, cv::Rect's convention
  double score;
};

// The detector's boxes on `grey` resized by `scale`, mapped back to the picture's pixels: a
// working-copy pixel column c covers the picture's columns c / scale … (c + 1) / scale.
std::vector<Detection> detect_at_scale(dlib::frontal_face_detector& detector, const cv::Mat& grey,
                                       double scale, double min_score) {
  cv::Mat copy = grey;
  if (scale != 1.0) {
    const cv::Size size(std::max(1, static_cast<int>(std::lround(grey.cols * scale))),
                        std::max(1, static_cast<int>(std::lround(grey.rows * scale))));
    cv::resize(grey, copy, size, 0, 0, scale < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  std::vector<dlib::rect_detection> found;
  detector(to_dlib(copy), found, min_score);
  const double sx = static_cast<double>(copy.cols) / grey.cols;
  const double sy = static_cast<double>(copy.rows) / grey.rows;
  std::vector<Detection> detections;
  for (const dlib::rect_detection& d : found) {
    const dlib::rectangle& r = d.rect;
    detections.push_back({cv::Rect2d(r.left() / sx, r.top() / sy, (r.right() + 1 - r.left()) / sx,
                                     (r.bottom() + 1 - r.top()) / sy),
                          d.detection_confidence});
  }
  return detections;
}

// The detector on a copy whose long side is at most detector_max_side, then, while nothing is
// found, on copies twice as large up to upsample_max_side (dlib's window is 80 px: a small face
// needs a larger copy).
std::vector<Detection> run_detector(const FaceModel& model, const cv::Mat& grey,
                                    const FaceOptions& options) {
  dlib::frontal_face_detector detector = model.detector;
  const double long_side = std::max(grey.cols, grey.rows);
  double scale = std::min(1.0, options.detector_max_side / long_side);
  std::vector<Detection> detections = detect_at_scale(detector, grey, scale, options.min_score);
  for (int step = 0; step < options.upsample_steps && detections.empty(); ++step) {
    const double larger = std::min(2.0 * scale, options.upsample_max_side / long_side);
    if (larger <= scale * 1.01) break;
    scale = larger;
    detections = detect_at_scale(detector, grey, scale, options.min_score);
  }
  return detections;
}

dlib::rectangle to_dlib(const cv::Rect2d& box) {
  return dlib::rectangle(std::lround(box.x), std::lround(box.y), std::lround(box.x + box.width) - 1,
                         std::lround(box.y + box.height) - 1);
}

Face place_landmarks(const FaceModel& model, const GreyImage& full, const Detection& detection) {
  const dlib::full_object_detection shape = model.predictor(full, to_dlib(detection.box));
  Face face;
  face.box = detection.box;
  face.score = detection.score;
  for (int k = 0; k < kFaceLandmarks; ++k) {
    const dlib::point& p = shape.part(static_cast<unsigned long>(k));
    face.landmarks[k] = Eigen::Vector2d(static_cast<double>(p.x()), static_cast<double>(p.y()));
  }
  face.yaw_estimate = estimate_yaw(face.landmarks);
  return face;
}

bool better_face(const Face& a, const Face& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.box.y != b.box.y) return a.box.y < b.box.y;
  return a.box.x < b.box.x;
}

// The left–right pairs of the 68-point layout; labels not listed map to themselves.
constexpr std::array<int, kFaceLandmarks> mirror_table() {
  std::array<int, kFaceLandmarks> m{};
  for (int i = 0; i < kFaceLandmarks; ++i) m[i] = i;
  constexpr int pairs[][2] = {{0, 16},  {1, 15},  {2, 14},  {3, 13},  {4, 12},  {5, 11},
                              {6, 10},  {7, 9},                                  // jaw
                              {17, 26}, {18, 25}, {19, 24}, {20, 23}, {21, 22},  // brows
                              {31, 35}, {32, 34},                                // nostrils
                              {36, 45}, {37, 44}, {38, 43}, {39, 42}, {40, 47}, {41, 46},  // eyes
                              {48, 54}, {49, 53}, {50, 52}, {55, 59}, {56, 58},  // outer lips
                              {60, 64}, {61, 63}, {65, 67}};                     // inner lips
  for (const auto& p : pairs) {
    m[p[0]] = p[1];
    m[p[1]] = p[0];
  }
  return m;
}

}  // namespace

FaceModelHandle load_face_model(const std::string& path) {
  ModelCache& cache = model_cache();
  std::promise<FaceModelHandle> promise;
  std::shared_future<FaceModelHandle> pending;
  {
    std::lock_guard<std::mutex> lock(cache.mutex);
    auto [it, inserted] = cache.models.try_emplace(path);
    if (inserted) {
      it->second = promise.get_future().share();
    } else {
      pending = it->second;
    }
  }
  if (pending.valid()) return pending.get();  // rethrows the reader's Error
  try {
    FaceModelHandle model = read_face_model(path);
    promise.set_value(model);
    return model;
  } catch (...) {
    {
      std::lock_guard<std::mutex> lock(cache.mutex);
      cache.models.erase(path);
    }
    promise.set_exception(std::current_exception());
    throw;
  }
}

std::shared_future<FaceModelHandle> preload_face_model(const std::string& path) {
  // A detached thread, not std::async: the future of std::async waits for the read when it is
  // destroyed, and a job that ends early (an input that cannot be read) would wait for a model
  // it never uses (~0.5 s on an idle machine, seconds on a busy one).
  auto promise = std::make_shared<std::promise<FaceModelHandle>>();
  std::shared_future<FaceModelHandle> model = promise->get_future().share();
  std::thread([promise, path] {
    try {
      promise->set_value(load_face_model(path));
    } catch (...) {
      promise->set_exception(std::current_exception());
    }
  }).detach();
  return model;
}

std::vector<Face> detect_faces(const cv::Mat& bgr, const FaceOptions& options) {
  ensure_valid(options);
  return detect_faces(bgr, *load_face_model(options.model_path), options);
}

std::vector<Face> detect_faces(const cv::Mat& bgr, const FaceModel& model,
                               const FaceOptions& options) {
  ensure_valid(options);
  if (bgr.empty()) return {};
  const cv::Mat grey = to_grey(bgr);
  const std::vector<Detection> detections = run_detector(model, grey, options);
  if (detections.empty()) return {};
  const GreyImage full = to_dlib(grey);
  std::vector<Face> faces;
  for (const Detection& d : detections) faces.push_back(place_landmarks(model, full, d));
  std::sort(faces.begin(), faces.end(), better_face);
  return faces;
}

double estimate_yaw(const FaceLandmarks& landmarks) {
  const double jaw_width = std::abs(landmarks[16].x() - landmarks[0].x());
  if (!(jaw_width > 0)) return 0.0;
  const double midline = 0.5 * (landmarks[0].x() + landmarks[16].x());
  return (landmarks[30].x() - midline) / jaw_width;
}

int mirror_label(int k) {
  CHARANIM_ASSERT(k >= 0 && k < kFaceLandmarks);
  static constexpr std::array<int, kFaceLandmarks> kMirror = mirror_table();
  return kMirror[static_cast<std::size_t>(k)];
}

FaceLandmarks mirrored_landmarks(const FaceLandmarks& landmarks, double axis_x) {
  FaceLandmarks mirrored;
  for (int k = 0; k < kFaceLandmarks; ++k) {
    const Eigen::Vector2d& p = landmarks[mirror_label(k)];
    mirrored[k] = Eigen::Vector2d(2.0 * axis_x - p.x(), p.y());
  }
  return mirrored;
}

Face mirrored_landmarks(const Face& face, double axis_x) {
  Face mirrored = face;
  mirrored.landmarks = mirrored_landmarks(face.landmarks, axis_x);
  // Box in cv::Rect's convention: columns x … x + width − 1 reflect to 2a − (x + width − 1) … 2a −
  // x.
  mirrored.box.x = 2.0 * axis_x - (face.box.x + face.box.width - 1.0);
  mirrored.yaw_estimate = -face.yaw_estimate;
  return mirrored;
}

}  // namespace charanim
