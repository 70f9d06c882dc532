#include "charanim/render/frame_renderer.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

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

// The box of output pixels that a layer can reach over t ∈ [0, 1]: its pixels at x and at
// x + D(x) (the motion is linear in t), grown by 2 px for bilinear sampling, clipped.
cv::Rect reach(const cv::Mat& alpha, const cv::Mat& d) {
  const cv::Rect box = cv::boundingRect(alpha > 0);
  if (box.area() == 0) return box;
  float x0 = static_cast<float>(box.x), y0 = static_cast<float>(box.y);
  float x1 = static_cast<float>(box.br().x - 1), y1 = static_cast<float>(box.br().y - 1);
  for (int y = box.y; y < box.br().y; ++y) {
    const std::uint8_t* a = alpha.ptr<std::uint8_t>(y);
    const cv::Vec2f* f = d.ptr<cv::Vec2f>(y);
    for (int x = box.x; x < box.br().x; ++x) {
      if (!a[x]) continue;
      const float qx = x + f[x][0], qy = y + f[x][1];
      x0 = std::min(x0, qx);
      x1 = std::max(x1, qx);
      y0 = std::min(y0, qy);
      y1 = std::max(y1, qy);
    }
  }
  const int l = static_cast<int>(std::floor(x0)) - 2, t = static_cast<int>(std::floor(y0)) - 2;
  const int r = static_cast<int>(std::ceil(x1)) + 3, b = static_cast<int>(std::ceil(y1)) + 3;
  return cv::Rect(l, t, r - l, b - t) & cv::Rect(0, 0, alpha.cols, alpha.rows);
}

// x / 255 rounded down, exact for 0 ≤ x ≤ 65280 + 255 (every product below), without a division:
// the loops stay in 16-bit lanes that the compiler vectorises.
inline std::uint16_t div255(std::uint32_t x) {
  return static_cast<std::uint16_t>((x + 1 + (x >> 8)) >> 8);
}

// Blends premultiplied layers la, lb (weights 1 − w, w) over `plate` into `out`, all the same
// size. Fixed-point weights (Q8) keep the blend exact and the output deterministic.
void blend(const cv::Mat& la, const cv::Mat& lb, const cv::Mat& plate, double w, cv::Mat out) {
  const int wb = static_cast<int>(std::lround(w * 256));
  const int wa = 256 - wb;
  if (plate.type() == CV_8UC4) {
    // A plate with alpha (straight BGRA): "over" in premultiplied terms, then back to straight
    // alpha for the writers. A fully transparent plate leaves the character alone.
    cv::parallel_for_(cv::Range(0, out.rows), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        const cv::Vec4b* pa = la.ptr<cv::Vec4b>(y);
        const cv::Vec4b* pb = lb.ptr<cv::Vec4b>(y);
        const cv::Vec4b* bg = plate.ptr<cv::Vec4b>(y);
        cv::Vec4b* o = out.ptr<cv::Vec4b>(y);
        for (int x = 0; x < out.cols; ++x) {
          const int alpha = (wa * pa[x][3] + wb * pb[x][3] + 128) >> 8;
          const int under = div255(bg[x][3] * (255 - alpha) + 127);  // plate coverage left
          const int total = alpha + under;
          if (total == 0) {
            o[x] = cv::Vec4b(0, 0, 0, 0);
            continue;
          }
          for (int c = 0; c < 3; ++c) {
            const int colour = (wa * pa[x][c] + wb * pb[x][c] + 128) >> 8;  // premultiplied
            const int premul = colour + div255(bg[x][c] * under + 127);
            o[x][c] = cv::saturate_cast<std::uint8_t>((premul * 255 + total / 2) / total);
          }
          o[x][3] = static_cast<std::uint8_t>(total);
        }
      }
    });
    return;
  }
  // Over an opaque plate: colour = A·(1 − w) + B·w (premultiplied), plus the plate under what
  // the layers leave uncovered. Every intermediate fits 16 bits: 16 pixels at a time in 16-bit
  // lanes, the scalar loop for the rest of a row (same arithmetic, same bytes).
  const auto ua = static_cast<std::uint16_t>(wa), ub = static_cast<std::uint16_t>(wb);
  cv::parallel_for_(cv::Range(0, out.rows), [&](const cv::Range& rows) {
    const cv::v_uint16x8 va = cv::v_setall_u16(ua), vb = cv::v_setall_u16(ub);
    const cv::v_uint16x8 half = cv::v_setall_u16(128), one = cv::v_setall_u16(1);
    const cv::v_uint16x8 round = cv::v_setall_u16(127), full = cv::v_setall_u16(255);
    // (x + 1 + (x >> 8)) >> 8 lane by lane: div255 above.
    const auto div = [&](const cv::v_uint16x8& x) { return cv::v_shr<8>(x + one + cv::v_shr<8>(x)); };
    const auto mix = [&](const cv::v_uint16x8& p, const cv::v_uint16x8& q) {
      return cv::v_shr<8>(cv::v_mul_wrap(p, va) + cv::v_mul_wrap(q, vb) + half);
    };
    for (int y = rows.start; y < rows.end; ++y) {
      const std::uint8_t* pa = la.ptr<std::uint8_t>(y);
      const std::uint8_t* pb = lb.ptr<std::uint8_t>(y);
      const std::uint8_t* bg = plate.ptr<std::uint8_t>(y);
      std::uint8_t* o = out.ptr<std::uint8_t>(y);
      int x = 0;
      for (; x + 16 <= out.cols; x += 16) {
        cv::v_uint8x16 a[4], b[4], g[3], q[4];
        cv::v_load_deinterleave(pa + 4 * x, a[0], a[1], a[2], a[3]);
        cv::v_load_deinterleave(pb + 4 * x, b[0], b[1], b[2], b[3]);
        cv::v_load_deinterleave(bg + 3 * x, g[0], g[1], g[2]);
        cv::v_uint16x8 a_lo, a_hi, b_lo, b_hi;
        cv::v_expand(a[3], a_lo, a_hi);
        cv::v_expand(b[3], b_lo, b_hi);
        const cv::v_uint16x8 keep_lo = full - mix(a_lo, b_lo), keep_hi = full - mix(a_hi, b_hi);
        for (int c = 0; c < 3; ++c) {
          cv::v_uint16x8 g_lo, g_hi;
          cv::v_expand(a[c], a_lo, a_hi);
          cv::v_expand(b[c], b_lo, b_hi);
          cv::v_expand(g[c], g_lo, g_hi);
          const cv::v_uint16x8 lo = mix(a_lo, b_lo) + div(cv::v_mul_wrap(g_lo, keep_lo) + round);
          const cv::v_uint16x8 hi = mix(a_hi, b_hi) + div(cv::v_mul_wrap(g_hi, keep_hi) + round);
          q[c] = cv::v_pack(lo, hi);  // saturates at 255
        }
        q[3] = cv::v_setall_u8(255);
        cv::v_store_interleave(o + 4 * x, q[0], q[1], q[2], q[3]);
      }
      for (; x < out.cols; ++x) {
        const std::uint8_t* a = pa + 4 * x;
        const std::uint8_t* b = pb + 4 * x;
        const std::uint8_t* g = bg + 3 * x;
        std::uint8_t* q = o + 4 * x;
        const std::uint16_t alpha = static_cast<std::uint16_t>((ua * a[3] + ub * b[3] + 128) >> 8);
        const std::uint16_t keep = static_cast<std::uint16_t>(255 - alpha);
        for (int c = 0; c < 3; ++c) {
          const std::uint16_t colour = static_cast<std::uint16_t>((ua * a[c] + ub * b[c] + 128) >> 8);
          const std::uint16_t v = static_cast<std::uint16_t>(colour + div255(g[c] * keep + 127));
          q[c] = static_cast<std::uint8_t>(std::min<std::uint16_t>(v, 255));
        }
        q[3] = 255;
      }
    }
  });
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
  // Only the pixels the layers can reach are warped and blended; the rest of every frame is the
  // plate as the blend leaves it under transparent layers, computed once.
  roi_ = reach(poses.a.alpha, d_ab_) | reach(poses.b.alpha, d_ba_);
  const cv::Mat clear = cv::Mat::zeros(a_.size(), CV_8UC4);
  empty_frame_.create(a_.size(), CV_8UC4);
  blend(clear, clear, plate_, 0, empty_frame_);
}

FrameRenderer::Layers FrameRenderer::warp_roi(double t) const {
  Layers& layers = layers_;
  if (roi_.area() == 0) return layers;
  layers.a.create(roi_.size(), CV_8UC4);
  layers.b.create(roi_.size(), CV_8UC4);
  if (t == 0) {
    a_(roi_).copyTo(layers.a);
  } else {
    remap_layer_into(a_, inverse_warp_map(d_ab_, t, inverse_, roi_, &scratch_), layers.a, &scratch_);
  }
  if (t == 1) {
    b_(roi_).copyTo(layers.b);
  } else {
    remap_layer_into(b_, inverse_warp_map(d_ba_, 1 - t, inverse_, roi_, &scratch_), layers.b, &scratch_);
  }
  return layers;
}

WarpedLayers FrameRenderer::warp(double t) const {
  WarpedLayers layers{cv::Mat::zeros(a_.size(), CV_8UC4), cv::Mat::zeros(a_.size(), CV_8UC4)};
  const Layers inner = warp_roi(t);
  if (roi_.area() == 0) return layers;
  inner.a.copyTo(layers.a(roi_));
  inner.b.copyTo(layers.b(roi_));
  return layers;
}

cv::Mat FrameRenderer::composite(const WarpedLayers& layers, double w) const {
  cv::Mat out(plate_.size(), CV_8UC4);
  blend(layers.a, layers.b, plate_, w, out);
  return out;
}

cv::Mat FrameRenderer::render(double t, double w) const {
  cv::Mat out;
  render_into(t, w, out);
  return out;
}

void FrameRenderer::render_into(double t, double w, cv::Mat& out) const {
  if (out.size() != empty_frame_.size() || out.type() != CV_8UC4 || !out.isContinuous() ||
      out.u == nullptr || out.u->refcount > 1) {
    out = empty_frame_.clone();  // a buffer of its own, not one another Mat still shares
  } else {
    // Only the pixels outside roi_: the blend below overwrites every pixel inside it.
    const int cols = out.cols, rows = out.rows;
    const cv::Rect strips[] = {{0, 0, cols, roi_.y},
                               {0, roi_.br().y, cols, rows - roi_.br().y},
                               {0, roi_.y, roi_.x, roi_.height},
                               {roi_.br().x, roi_.y, cols - roi_.br().x, roi_.height}};
    for (const cv::Rect& r : strips)
      if (r.area() > 0) empty_frame_(r).copyTo(out(r));
  }
  if (roi_.area() == 0) return;
  const Layers layers = warp_roi(t);
  blend(layers.a, layers.b, plate_(roi_), w, out(roi_));
}

}  // namespace charanim
