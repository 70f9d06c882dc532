#include "charanim/correspond/keypose.hpp"

#include "charanim/core/error.hpp"

namespace charanim {

KeyPoses make_mirror_poses(const Image& image, const Matte& matte, const cv::Rect& part) {
  CHARANIM_ASSERT(matte.alpha.size() == image.size());
  const cv::Rect r = part & cv::Rect(0, 0, image.width(), image.height());
  CHARANIM_ASSERT(r.area() > 0);
  KeyPoses poses;
  poses.part = r;
  poses.a.bgr = image.bgr.clone();
  poses.a.alpha = matte.alpha.clone();
  poses.b.bgr = image.bgr.clone();
  poses.b.alpha = matte.alpha.clone();
  cv::flip(image.bgr(r), poses.b.bgr(r), 1);
  cv::flip(matte.alpha(r), poses.b.alpha(r), 1);
  return poses;
}

}  // namespace charanim
