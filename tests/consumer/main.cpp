// Uses the installed library: fit a displacement field and evaluate it; the face stage (dlib)
// links too, a picture without a face giving no face.
#include <charanim/core/error.hpp>
#include <charanim/face/landmarks.hpp>
#include <charanim/regression/erbf.hpp>
#include <charanim/version.hpp>

#include <cstdio>

int main() {
  charanim::Anchors anchors;
  anchors.from.resize(3, 2);
  anchors.from << 0, 0, 10, 0, 0, 10;
  anchors.to = anchors.from.array() + 1.0;
  anchors.weight = Eigen::VectorXd::Ones(3);
  charanim::ErbfOptions options;
  options.kernels = 0;
  const charanim::ErbfField field = charanim::fit_erbf(anchors, options);
  const Eigen::Vector2d d = field.evaluate(Eigen::Vector2d(5, 5));
  std::printf("charanim %s: displacement at (5, 5) = (%.3f, %.3f)\n", charanim::kVersion, d.x(), d.y());
  if (!(std::abs(d.x() - 1) < 1e-9 && std::abs(d.y() - 1) < 1e-9)) return 1;
  charanim::FaceOptions face;
  face.model_path = "/nonexistent/face-model.dat";
  try {
    charanim::detect_faces(cv::Mat(100, 100, CV_8UC3, cv::Scalar::all(0)), face);
    return 1;
  } catch (const charanim::Error& e) {
    std::printf("face stage: %s\n", e.what());
  }
  return charanim::mirror_label(36) == 45 ? 0 : 1;
}
