#include "charanim/correspond/keypose.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

namespace {

// dst = src mirrored inside `box` (a copy of src elsewhere).
cv::Mat mirrored_in_box(const cv::Mat& src, const cv::Rect& box) {
  cv::Mat out = src.clone();
  cv::flip(src(box), out(box), 1);
  return out;
}

// The part layer (A's pixels weighted by the part mask) mirrored inside the box and laid over
// the rest of the character (A's pixels weighted by 1 − mask): "over" with straight alpha.
void mirror_part_over_rest(const cv::Mat& bgr, const cv::Mat& alpha, const cv::Mat& mask,
                           const cv::Rect& box, cv::Mat* out_bgr, cv::Mat* out_alpha) {
  cv::Mat part_alpha(alpha.size(), CV_8UC1), rest_alpha(alpha.size(), CV_8UC1);
  for (int y = 0; y < alpha.rows; ++y) {
    const std::uint8_t* a = alpha.ptr<std::uint8_t>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    std::uint8_t* p = part_alpha.ptr<std::uint8_t>(y);
    std::uint8_t* r = rest_alpha.ptr<std::uint8_t>(y);
    for (int x = 0; x < alpha.cols; ++x) {
      p[x] = static_cast<std::uint8_t>((a[x] * m[x] + 127) / 255);
      r[x] = static_cast<std::uint8_t>((a[x] * (255 - m[x]) + 127) / 255);
    }
  }
  const cv::Mat top_bgr = mirrored_in_box(bgr, box);
  const cv::Mat top_alpha = mirrored_in_box(part_alpha, box);
  *out_bgr = bgr.clone();
  *out_alpha = cv::Mat(alpha.size(), CV_8UC1);
  for (int y = 0; y < alpha.rows; ++y) {
    const cv::Vec3b* tc = top_bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* rc = bgr.ptr<cv::Vec3b>(y);
    const std::uint8_t* ta = top_alpha.ptr<std::uint8_t>(y);
    const std::uint8_t* ra = rest_alpha.ptr<std::uint8_t>(y);
    cv::Vec3b* oc = out_bgr->ptr<cv::Vec3b>(y);
    std::uint8_t* oa = out_alpha->ptr<std::uint8_t>(y);
    for (int x = 0; x < alpha.cols; ++x) {
      const double at = ta[x] / 255.0, ar = ra[x] / 255.0 * (1 - at);
      const double ao = at + ar;
      oa[x] = static_cast<std::uint8_t>(std::lround(255 * ao));
      if (ao > 0) {
        for (int c = 0; c < 3; ++c) oc[x][c] = static_cast<std::uint8_t>(std::lround((tc[x][c] * at + rc[x][c] * ar) / ao));
      } else {
        oc[x] = rc[x];
      }
    }
  }
}

}  // namespace

KeyPoses make_mirror_poses(const Image& image, const Matte& matte, const MovingPart& part) {
  CHARANIM_ASSERT(matte.alpha.size() == image.size() && part.mask.size() == image.size());
  const cv::Rect box = part.box & cv::Rect(0, 0, image.width(), image.height());
  CHARANIM_ASSERT(box.area() > 0);
  KeyPoses poses;
  poses.kind = KeyPoseKind::mirror;
  poses.part = part;
  poses.part.box = box;
  poses.a.bgr = image.bgr.clone();
  poses.a.alpha = matte.alpha.clone();
  const cv::Mat flipped_bgr = mirrored_in_box(image.bgr, box);
  const cv::Mat flipped_alpha = mirrored_in_box(matte.alpha, box);
  if (part.kind == "whole") {
    // The whole character: B is the plain mirror inside the box.
    poses.b.bgr = flipped_bgr;
    poses.b.alpha = flipped_alpha;
  } else {
    mirror_part_over_rest(image.bgr, matte.alpha, part.mask, box, &poses.b.bgr, &poses.b.alpha);
  }
  return poses;
}

KeyPoses make_two_picture_poses(const Image& a, const Matte& matte_a, const Image& b,
                                const Matte& matte_b) {
  if (a.size() != b.size()) {
    throw Error(ErrorCode::input, "the second pose is " + std::to_string(b.width()) + "x" +
                                      std::to_string(b.height()) + " but the picture is " +
                                      std::to_string(a.width()) + "x" + std::to_string(a.height()) +
                                      "; both poses must have the same size");
  }
  KeyPoses poses;
  poses.kind = KeyPoseKind::second_picture;
  poses.a = {a.bgr.clone(), matte_a.alpha.clone()};
  poses.b = {b.bgr.clone(), matte_b.alpha.clone()};
  poses.part.kind = "whole";
  poses.part.reason = "two pictures: the whole character moves";
  poses.part.mask = (matte_a.alpha > 0) | (matte_b.alpha > 0);
  poses.part.box = matte_a.box | matte_b.box;
  return poses;
}

}  // namespace charanim
