#pragma once
// Faces: dlib's HOG face detector and its 68-point shape predictor (the iBUG 300-W layout).
//
// detect_faces() finds the faces of a picture with the detector on a reduced copy, then places
// the 68 landmarks with the shape predictor on the picture itself, so that they are at full
// resolution. The predictor is a file (`libdlib-data` installs it); it is read once per process
// and path, and preload_face_model() reads it on a thread of its own, so that a caller can load
// it while other work runs. A model file that is missing or is not a shape predictor is an
// Error(ErrorCode::input) whose message names the path; a picture without a face is an empty
// vector. The two cases are distinct, so that a caller can fall back to other detectors and say
// which one it used.
//
// Landmark labels (0-based, as dlib numbers them): jaw 0–16, right brow 17–21, left brow 22–26,
// nose bridge 27–30 (30 = tip), nostrils 31–35, eyes 36–41 and 42–47, outer lips 48–59, inner
// lips 60–67. "Right" and "left" are the subject's: label 36 (an outer eye corner) lies on the
// picture's left in a frontal face. Coordinates follow core/image.hpp.

#include <array>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace charanim {

constexpr int kFaceLandmarks = 68;
using FaceLandmarks = std::array<Eigen::Vector2d, kFaceLandmarks>;

// Where Debian's libdlib-data installs the 68-point shape predictor.
inline constexpr const char* kDefaultFaceModelPath =
    "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

struct FaceOptions {
  std::string model_path = kDefaultFaceModelPath;  // the 68-point shape predictor file
  int detector_max_side = 800;  // the detector runs on a copy whose long side is at most this
  int upsample_steps = 1;  // when none is found, retries on copies 2×, 4×… larger (0 = none)
  int upsample_max_side = 1600;  // an upsampled copy's long side stays within this
  double min_score = 0.0;        // detections scoring below this are dropped (dlib's threshold)
  std::optional<std::string> validate() const;
};

struct Face {
  cv::Rect2d box;           // the detector's box: columns x … x + width − 1, rows likewise
  FaceLandmarks landmarks;  // the 68 points in the picture's pixels (whole pixels, as dlib's)
  double score = 0;         // the detector's confidence (≥ min_score; 0 is dlib's threshold)
  // The nose tip's (30) offset from the jaw's midline, (x30 − (x0 + x16)/2) / |x16 − x0|: 0 for
  // a frontal face, positive when the nose is toward the picture's right (the head turned to
  // the subject's left), about ±0.5 in profile. A 2-D measure, no 3-D model.
  double yaw_estimate = 0;
};

// The loaded models: the built-in HOG detector and the 68-point shape predictor. Immutable and
// shared; detect_faces() may run on several threads with one model.
class FaceModel;
using FaceModelHandle = std::shared_ptr<const FaceModel>;

// The model of `path`, read from the file the first time a path is asked for in the process and
// shared after (concurrent callers for one path wait for one read). Throws Error(input) naming
// the path when the file is missing or is not a shape predictor; a failed read is not kept, so a
// later call tries again.
FaceModelHandle load_face_model(const std::string& path);

// Starts load_face_model(path) on a thread of its own; get() returns the model or rethrows its
// Error. Destroying the future does not wait for the read: a job that ends early does not
// wait for a model it never uses (the read goes on and fills the process's cache).
std::shared_future<FaceModelHandle> preload_face_model(const std::string& path);

// The faces of `bgr` (CV_8UC3) scoring at least options.min_score, best score first (equal
// scores: by box position), each with its 68 landmarks. Empty when there is none. Deterministic.
// Throws Error(usage) for invalid options and Error(input) when the model cannot be read.
std::vector<Face> detect_faces(const cv::Mat& bgr, const FaceOptions& options);
// The same with a model already loaded (options.model_path is not read).
std::vector<Face> detect_faces(const cv::Mat& bgr, const FaceModel& model,
                               const FaceOptions& options);

// The nose-offset yaw of `landmarks` (Face::yaw_estimate); 0 when the jaw has no width.
double estimate_yaw(const FaceLandmarks& landmarks);

// The label of the point that takes label k's place when a face is mirrored left–right: jaw
// k ↔ 16 − k, brows 17–21 ↔ 26–22, nose bridge 27–30 fixed, nostrils 31 ↔ 35, 32 ↔ 34, 33
// fixed, eyes 36–41 ↔ 45, 44, 43, 42, 47, 46, outer lips 48–50 ↔ 54–52, 51 fixed, 55–56 ↔ 59–58,
// 57 fixed, inner lips 60–61 ↔ 64–63, 62 fixed, 65 ↔ 67, 66 fixed. An involution.
int mirror_label(int k);

// The landmarks of the mirror image about the vertical line x = axis_x, labelled as a face:
// B[k] = reflect(A[mirror_label(k)]), reflect(x, y) = (2·axis_x − x, y).
FaceLandmarks mirrored_landmarks(const FaceLandmarks& landmarks, double axis_x);
// The whole face mirrored: landmarks as above, the box reflected, the yaw negated.
Face mirrored_landmarks(const Face& face, double axis_x);

}  // namespace charanim
