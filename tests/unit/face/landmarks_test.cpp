#include "charanim/face/landmarks.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/io/image_io.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

Eigen::Vector2d on_ellipse(const Eigen::Vector2d& centre, double rx, double ry, double degrees) {
  const double t = degrees * std::numbers::pi / 180.0;
  return centre + Eigen::Vector2d(rx * std::cos(t), -ry * std::sin(t));  // y down: +90° is up
}

// A frontal face drawn from the 68-point layout's geometry (not from mirror_label): jaw on a
// half-ellipse from the picture's left to its right, brows and nostrils left to right, eyes and
// lips as ellipses traced from their left corner over the top. The features are at
// axis_x ± feature_dx + shift; each eye has its own size. Symmetric about axis_x when shift is 0
// and the eyes are the same size.
FaceLandmarks synthetic_face(double axis_x, double shift, double right_eye = 8,
                             double left_eye = 8) {
  FaceLandmarks p;
  const double y0 = 200;
  for (int k = 0; k <= 16; ++k) {
    p[k] = on_ellipse({axis_x, y0}, 70, 90, 180.0 + 180.0 * k / 16.0);
  }
  for (int k = 0; k < 5; ++k) {
    p[17 + k] = Eigen::Vector2d(axis_x + shift - 55 + 10 * k, y0 - 45 - 2 * k);
    p[22 + k] = Eigen::Vector2d(axis_x + shift + 15 + 10 * k, y0 - 53 + 2 * k);
  }
  for (int k = 0; k < 4; ++k) p[27 + k] = Eigen::Vector2d(axis_x + shift, y0 - 25 + 12 * k);
  for (int k = 0; k < 5; ++k) p[31 + k] = Eigen::Vector2d(axis_x + shift - 12 + 6 * k, y0 + 28);
  const double eye_angles[6] = {180, 120, 60, 0, -60, -120};
  for (int k = 0; k < 6; ++k) {
    p[36 + k] = on_ellipse({axis_x + shift - 30, y0 - 25}, 2 * right_eye, right_eye, eye_angles[k]);
    p[42 + k] = on_ellipse({axis_x + shift + 30, y0 - 25}, 2 * left_eye, left_eye, eye_angles[k]);
  }
  for (int k = 0; k < 12; ++k)
    p[48 + k] = on_ellipse({axis_x + shift, y0 + 50}, 25, 10, 180 - 30 * k);
  for (int k = 0; k < 8; ++k)
    p[60 + k] = on_ellipse({axis_x + shift, y0 + 50}, 18, 4, 180 - 45 * k);
  return p;
}

double mean_x(const FaceLandmarks& p, int first, int last) {
  double s = 0;
  for (int k = first; k <= last; ++k) s += p[k].x();
  return s / (last - first + 1);
}

double mean_y(const FaceLandmarks& p, int first, int last) {
  double s = 0;
  for (int k = first; k <= last; ++k) s += p[k].y();
  return s / (last - first + 1);
}

double interocular(const FaceLandmarks& p) {
  return std::hypot(mean_x(p, 42, 47) - mean_x(p, 36, 41), mean_y(p, 42, 47) - mean_y(p, 36, 41));
}

// The layout's order along x that any face with the right labels keeps (the subject's right on
// the picture's left).
void expect_left_to_right_semantics(const FaceLandmarks& p) {
  EXPECT_LT(p[0].x(), p[8].x());
  EXPECT_LT(p[8].x(), p[16].x());
  EXPECT_LT(p[17].x(), p[21].x());
  EXPECT_LT(p[21].x(), p[22].x());
  EXPECT_LT(p[22].x(), p[26].x());
  EXPECT_LT(p[36].x(), p[39].x());  // outer corner of the picture-left eye, then its inner one
  EXPECT_LT(p[39].x(), p[42].x());
  EXPECT_LT(p[42].x(), p[45].x());
  EXPECT_LT(p[37].y(), p[41].y());  // upper lid above lower lid
  EXPECT_LT(p[31].x(), p[35].x());
  EXPECT_LT(p[48].x(), p[54].x());
  EXPECT_LT(p[51].y(), p[57].y());
  EXPECT_LT(p[60].x(), p[64].x());
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

std::vector<std::filesystem::path> face_pictures(const std::filesystem::path& data) {
  std::vector<std::filesystem::path> pictures;
  if (!std::filesystem::is_directory(data / "faces")) return pictures;
  for (const auto& entry : std::filesystem::directory_iterator(data / "faces")) {
    if (entry.path().extension() == ".png") pictures.push_back(entry.path());
  }
  std::sort(pictures.begin(), pictures.end());
  return pictures;
}

bool model_installed() { return std::filesystem::is_regular_file(kDefaultFaceModelPath); }

#define CHARANIM_REQUIRE_FACE_MODEL() \
  if (!model_installed())             \
  GTEST_SKIP() << kDefaultFaceModelPath << " not installed (libdlib-data): face test skipped"

TEST(FaceLandmarks, MirrorLabelIsAnInvolutionWithTheMidlineFixed) {
  std::set<int> fixed;
  for (int k = 0; k < kFaceLandmarks; ++k) {
    const int m = mirror_label(k);
    ASSERT_GE(m, 0);
    ASSERT_LT(m, kFaceLandmarks);
    EXPECT_EQ(mirror_label(m), k) << "label " << k;
    if (m == k) fixed.insert(k);
  }
  EXPECT_EQ(fixed, (std::set<int>{8, 27, 28, 29, 30, 33, 51, 57, 62, 66}));
  EXPECT_EQ(mirror_label(0), 16);
  EXPECT_EQ(mirror_label(17), 26);
  EXPECT_EQ(mirror_label(36), 45);
  EXPECT_EQ(mirror_label(40), 47);
  EXPECT_EQ(mirror_label(41), 46);
  EXPECT_EQ(mirror_label(48), 54);
  EXPECT_EQ(mirror_label(55), 59);
  EXPECT_EQ(mirror_label(65), 67);
}

TEST(FaceLandmarks, MirroringASymmetricFaceGivesItBack) {
  const double axis = 160.5;
  const FaceLandmarks face = synthetic_face(axis, 0);
  const FaceLandmarks mirrored = mirrored_landmarks(face, axis);
  for (int k = 0; k < kFaceLandmarks; ++k) {
    EXPECT_NEAR((mirrored[k] - face[k]).norm(), 0.0, 1e-9) << "label " << k;
  }
  EXPECT_NEAR(estimate_yaw(face), 0.0, 1e-12);
}

TEST(FaceLandmarks, MirroringAnAsymmetricFaceKeepsTheLabelsMeaning) {
  const double axis = 150;
  const FaceLandmarks a = synthetic_face(170, 12, 6, 10);  // turned, eyes of two sizes
  expect_left_to_right_semantics(a);
  const FaceLandmarks b = mirrored_landmarks(a, axis);
  expect_left_to_right_semantics(b);
  // B's outer corner of the picture-left eye is the reflection of A's picture-right outer corner.
  EXPECT_NEAR(b[36].x(), 2 * axis - a[45].x(), 1e-9);
  EXPECT_NEAR(b[36].y(), a[45].y(), 1e-9);
  // The larger eye moves to the other side, and the nose offset flips.
  EXPECT_GT(std::abs(b[37].y() - b[41].y()), std::abs(a[37].y() - a[41].y()) + 1);
  EXPECT_NEAR(std::abs(b[37].y() - b[41].y()), std::abs(a[43].y() - a[47].y()), 1e-9);
  EXPECT_GT(estimate_yaw(a), 0.05);
  EXPECT_NEAR(estimate_yaw(b), -estimate_yaw(a), 1e-12);
  const FaceLandmarks back = mirrored_landmarks(b, axis);
  for (int k = 0; k < kFaceLandmarks; ++k) EXPECT_NEAR((back[k] - a[k]).norm(), 0.0, 1e-9);

  Face face;
  face.landmarks = a;
  face.box = cv::Rect2d(100, 120, 140, 160);
  face.yaw_estimate = estimate_yaw(a);
  const Face mirrored = mirrored_landmarks(face, axis);
  EXPECT_DOUBLE_EQ(mirrored.box.x, 2 * axis - (100 + 140 - 1));
  EXPECT_DOUBLE_EQ(mirrored.box.width, 140);
  EXPECT_DOUBLE_EQ(mirrored.yaw_estimate, -face.yaw_estimate);
  EXPECT_EQ(mirrored.landmarks[36], b[36]);
}

TEST(FaceLandmarks, OptionsAreValidated) {
  EXPECT_FALSE(FaceOptions{}.validate());
  // Each setter alone makes the defaults invalid.
  const std::vector<void (*)(FaceOptions&)> bad = {[](FaceOptions& o) { o.model_path.clear(); },
                                                   [](FaceOptions& o) { o.detector_max_side = 79; },
                                                   [](FaceOptions& o) { o.upsample_steps = -1; },
                                                   [](FaceOptions& o) { o.upsample_steps = 5; },
                                                   [](FaceOptions& o) { o.upsample_max_side = 0; },
                                                   [](FaceOptions& o) { o.min_score = std::nan(""); },
                                                   [](FaceOptions& o) { o.min_score = 11; }};
  for (std::size_t i = 0; i < bad.size(); ++i) {
    FaceOptions o;
    bad[i](o);
    EXPECT_TRUE(o.validate()) << "setter " << i;
  }
  FaceOptions o;
  o.detector_max_side = 10;
  EXPECT_THROW(detect_faces(cv::Mat(100, 100, CV_8UC3, cv::Scalar::all(128)), o), Error);
}

TEST(FaceLandmarks, AMissingOrForeignModelFileIsAnInputErrorNamingThePath) {
  test::ScratchDir scratch;
  const std::string missing = (scratch / "no-such-model.dat").string();
  const std::string foreign = (scratch / "not-a-model.dat").string();
  std::ofstream(foreign) << "this is not a shape predictor\n";
  for (const std::string& path : {missing, foreign, scratch.path().string()}) {
    FaceOptions options;
    options.model_path = path;
    try {
      detect_faces(cv::Mat(120, 120, CV_8UC3, cv::Scalar::all(90)), options);
      ADD_FAILURE() << "no error for " << path;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::input);
      EXPECT_NE(std::string(e.what()).find("'" + path + "'"), std::string::npos) << e.what();
    }
    EXPECT_THROW(preload_face_model(path).get(), Error);
  }
}

TEST(FaceLandmarks, TheModelIsLoadedOncePerProcess) {
  CHARANIM_REQUIRE_FACE_MODEL();
  std::shared_future<FaceModelHandle> early = preload_face_model(kDefaultFaceModelPath);
  const FaceModelHandle model = load_face_model(kDefaultFaceModelPath);
  EXPECT_EQ(early.get().get(), model.get());
  EXPECT_EQ(load_face_model(kDefaultFaceModelPath).get(), model.get());
}

TEST(FaceLandmarks, APictureWithoutAFaceGivesNoFace) {
  CHARANIM_REQUIRE_FACE_MODEL();
  cv::Mat picture(300, 400, CV_8UC3, cv::Scalar(40, 120, 200));
  cv::circle(picture, {200, 150}, 60, cv::Scalar(250, 250, 250), cv::FILLED);
  EXPECT_TRUE(detect_faces(picture, FaceOptions{}).empty());
  EXPECT_TRUE(detect_faces(cv::Mat(), FaceOptions{}).empty());
}

TEST(FaceLandmarks, EveryFacePictureHasAFaceWithSensibleLandmarks) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  CHARANIM_REQUIRE_FACE_MODEL();
  const std::vector<std::filesystem::path> pictures = face_pictures(data);
  if (pictures.empty()) GTEST_SKIP() << "no faces/ folder in " << data;
  for (const std::filesystem::path& path : pictures) {
    SCOPED_TRACE(path.filename().string());
    const Image image = read_image(path);
    const std::vector<Face> faces = detect_faces(image.bgr, FaceOptions{});
    ASSERT_FALSE(faces.empty());
    for (std::size_t i = 1; i < faces.size(); ++i) EXPECT_GE(faces[i - 1].score, faces[i].score);
    const Face& face = faces.front();
    EXPECT_GE(face.score, 0.0);
    for (const Eigen::Vector2d& p : face.landmarks) {
      EXPECT_TRUE(p.x() >= 0 && p.x() <= image.width() - 1 && p.y() >= 0 &&
                  p.y() <= image.height() - 1)
          << p.transpose();
    }
    EXPECT_LT(mean_y(face.landmarks, 36, 47), mean_y(face.landmarks, 48, 67));  // eyes, mouth
    EXPECT_LT(mean_x(face.landmarks, 36, 41), mean_x(face.landmarks, 42, 47));
    EXPECT_TRUE((cv::Rect2d(0, 0, image.width(), image.height()) & face.box).area() > 0);
    EXPECT_LT(std::abs(face.yaw_estimate), 0.5);
  }
}

// The detector and predictor on the flipped picture agree with mirrored_landmarks() of the
// picture's own face: the permutation is the one dlib's model was trained with.
TEST(FaceLandmarks, TheFlippedPictureHasTheMirroredLandmarks) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  CHARANIM_REQUIRE_FACE_MODEL();
  const std::vector<std::filesystem::path> pictures = face_pictures(data);
  if (pictures.empty()) GTEST_SKIP() << "no faces/ folder in " << data;
  for (const std::filesystem::path& path : pictures) {
    SCOPED_TRACE(path.filename().string());
    const cv::Mat bgr = read_image(path).bgr;
    cv::Mat flipped;
    cv::flip(bgr, flipped, 1);
    const std::vector<Face> a = detect_faces(bgr, FaceOptions{});
    const std::vector<Face> b = detect_faces(flipped, FaceOptions{});
    ASSERT_FALSE(a.empty());
    ASSERT_FALSE(b.empty());
    // cv::flip maps column c to width − 1 − c: the axis is x = (width − 1) / 2. The detector's
    // box on the flipped picture need not be the mirror of the box (another pyramid level), so
    // the landmarks agree loosely; reflecting without relabelling must be far worse.
    const double axis = (bgr.cols - 1) / 2.0;
    const FaceLandmarks expected = mirrored_landmarks(a.front().landmarks, axis);
    std::vector<double> errors, unlabelled;
    for (int k = 0; k < kFaceLandmarks; ++k) {
      const Eigen::Vector2d reflected(2 * axis - a.front().landmarks[k].x(),
                                      a.front().landmarks[k].y());
      errors.push_back((b.front().landmarks[k] - expected[k]).norm());
      unlabelled.push_back((b.front().landmarks[k] - reflected).norm());
    }
    const double iod = interocular(expected);
    EXPECT_LT(median(errors), 0.25 * iod) << "boxes " << a.front().box << " " << b.front().box;
    EXPECT_LT(median(errors), 0.3 * median(unlabelled));
  }
}

TEST(FaceLandmarks, DetectionIsDeterministicAcrossCallsAndThreads) {
  CHARANIM_REQUIRE_SHARED_DATA(data);
  CHARANIM_REQUIRE_FACE_MODEL();
  const std::vector<std::filesystem::path> pictures = face_pictures(data);
  if (pictures.empty()) GTEST_SKIP() << "no faces/ folder in " << data;
  const cv::Mat bgr = read_image(pictures.front()).bgr;
  const std::vector<Face> first = detect_faces(bgr, FaceOptions{});
  std::vector<Face> on_thread;
  std::thread worker([&] { on_thread = detect_faces(bgr, FaceOptions{}); });
  const std::vector<Face> second = detect_faces(bgr, FaceOptions{});
  worker.join();
  for (const std::vector<Face>* other :
       {&second, static_cast<const std::vector<Face>*>(&on_thread)}) {
    ASSERT_EQ(other->size(), first.size());
    for (std::size_t i = 0; i < first.size(); ++i) {
      EXPECT_EQ((*other)[i].score, first[i].score);
      EXPECT_EQ((*other)[i].box, first[i].box);
      EXPECT_EQ((*other)[i].landmarks, first[i].landmarks);
    }
  }
}

}  // namespace
}  // namespace charanim
