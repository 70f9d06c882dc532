#include "charanim/render/frame_renderer.hpp"

#include <opencv2/core/utility.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/image.hpp"

namespace charanim {

namespace {

// Premultiplied BGRA: colours scaled by coverage, so that bilinear sampling across the
// silhouette does not pull in the colour of pixels outside the character.
cv::Mat premultiplied(const KeyPose& pose) {
  cv::Mat out = to_bgra(pose.bgr, pose.alpha);
  out.forEach<cv::Vec4b>([](cv::Vec4b& p, const int*) {
    const int a = p[3];
    for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>((p[c] * a + 127) / 255);
  });
  return out;
}

}  // namespace

FrameRenderer::FrameRenderer(const KeyPoses& poses, cv::Mat d_ab, cv::Mat d_ba, cv::Mat plate,
                             InverseMapOptions inverse)
    : a_(premultiplied(poses.a)),
      b_(premultiplied(poses.b)),
      d_ab_(std::move(d_ab)),
      d_ba_(std::move(d_ba)),
      plate_(std::move(plate)),
      inverse_(inverse) {
  CHARANIM_ASSERT(d_ab_.type() == CV_32FC2 && d_ab_.size() == a_.size());
  CHARANIM_ASSERT(d_ba_.type() == CV_32FC2 && d_ba_.size() == b_.size());
  CHARANIM_ASSERT((plate_.type() == CV_8UC3 || plate_.type() == CV_8UC4) &&
                  plate_.size() == a_.size());
}

WarpedLayers FrameRenderer::warp(double t) const {
  WarpedLayers layers;
  layers.a = t == 0 ? a_.clone() : remap_layer(a_, inverse_warp_map(d_ab_, t, inverse_));
  layers.b = t == 1 ? b_.clone() : remap_layer(b_, inverse_warp_map(d_ba_, 1 - t, inverse_));
  return layers;
}

cv::Mat FrameRenderer::composite(const WarpedLayers& layers, double w) const {
  cv::Mat out(plate_.size(), CV_8UC4);
  // Fixed-point weights (Q8) keep the blend exact and the output deterministic.
  const int wb = static_cast<int>(std::lround(w * 256));
  const int wa = 256 - wb;
  if (plate_.type() == CV_8UC4) {
    // A plate with alpha (straight BGRA): "over" in premultiplied terms, then back to straight
    // alpha for the writers. A fully transparent plate leaves the character alone.
    cv::parallel_for_(cv::Range(0, out.rows), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        const cv::Vec4b* pa = layers.a.ptr<cv::Vec4b>(y);
        const cv::Vec4b* pb = layers.b.ptr<cv::Vec4b>(y);
        const cv::Vec4b* bg = plate_.ptr<cv::Vec4b>(y);
        cv::Vec4b* o = out.ptr<cv::Vec4b>(y);
        for (int x = 0; x < out.cols; ++x) {
          const int alpha = (wa * pa[x][3] + wb * pb[x][3] + 128) >> 8;
          const int under = (bg[x][3] * (255 - alpha) + 127) / 255;  // plate coverage left
          const int total = alpha + under;
          if (total == 0) {
            o[x] = cv::Vec4b(0, 0, 0, 0);
            continue;
          }
          for (int c = 0; c < 3; ++c) {
            const int colour = (wa * pa[x][c] + wb * pb[x][c] + 128) >> 8;  // premultiplied
            const int premul = colour + (bg[x][c] * under + 127) / 255;
            o[x][c] = cv::saturate_cast<std::uint8_t>((premul * 255 + total / 2) / total);
          }
          o[x][3] = static_cast<std::uint8_t>(total);
        }
      }
    });
    return out;
  }
  cv::parallel_for_(cv::Range(0, out.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const cv::Vec4b* pa = layers.a.ptr<cv::Vec4b>(y);
      const cv::Vec4b* pb = layers.b.ptr<cv::Vec4b>(y);
      const cv::Vec3b* bg = plate_.ptr<cv::Vec3b>(y);
      cv::Vec4b* o = out.ptr<cv::Vec4b>(y);
      for (int x = 0; x < out.cols; ++x) {
        const int alpha = (wa * pa[x][3] + wb * pb[x][3] + 128) >> 8;  // 0–255
        for (int c = 0; c < 3; ++c) {
          const int colour = (wa * pa[x][c] + wb * pb[x][c] + 128) >> 8;  // premultiplied
          o[x][c] = cv::saturate_cast<std::uint8_t>(colour + (bg[x][c] * (255 - alpha) + 127) / 255);
        }
        o[x][3] = 255;
      }
    }
  });
  return out;
}

cv::Mat FrameRenderer::render(double t, double w) const { return composite(warp(t), w); }

}  // namespace charanim
