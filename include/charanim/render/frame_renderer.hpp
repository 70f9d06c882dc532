#pragma once
// Frames between two key poses (paper §5, end): frame t warps A forward by t·D_AB and B forward
// by (1 − t)·D_BA, blends their colours with weights (1 − w, w), and composites the result over
// the background plate.

#include <opencv2/core.hpp>

#include "charanim/correspond/keypose.hpp"
#include "charanim/warp/inverse_map.hpp"

namespace charanim {

// The two warped layers of one frame, premultiplied BGRA (CV_8UC4).
struct WarpedLayers {
  cv::Mat a;
  cv::Mat b;
};

class FrameRenderer {
 public:
  // d_ab and d_ba are CV_32FC2 displacement fields on A's and B's pixels; plate is CV_8UC3
  // (opaque) or CV_8UC4 (straight alpha, e.g. all zero for a transparent background).
  FrameRenderer(const KeyPoses& poses, cv::Mat d_ab, cv::Mat d_ba, cv::Mat plate,
                InverseMapOptions inverse = {});

  // Both layers warped to time t.
  WarpedLayers warp(double t) const;

  // The frame at time t with blend weight w for B: BGRA, opaque over an opaque plate, straight
  // alpha over a plate with alpha. Reuses the renderer's buffers: one call at a time.
  cv::Mat render(double t, double w) const;

  // The same into `out`, reusing its buffer when it is a frame of this size that no other Mat
  // shares (a frame loop that keeps two buffers and swaps them allocates nothing per frame).
  void render_into(double t, double w, cv::Mat& out) const;

  // Composites blended layers over the plate.
  cv::Mat composite(const WarpedLayers& layers, double w) const;

 private:
  struct Layers {  // the two warped layers over roi_ only
    cv::Mat a, b;
  };
  Layers warp_roi(double t) const;

  cv::Mat a_;  // premultiplied BGRA
  cv::Mat b_;
  cv::Mat d_ab_, d_ba_, plate_;
  InverseMapOptions inverse_;
  cv::Rect roi_;          // the output pixels either layer can reach over t ∈ [0, 1]
  mutable WarpScratch scratch_;  // reused by every frame: render() is not reentrant
  mutable Layers layers_;
  cv::Mat empty_frame_;   // the frame with both layers transparent (the plate as blended)
};

}  // namespace charanim
