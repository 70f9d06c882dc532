#pragma once
// The correspondence stage (paper §5.2): weighted anchor pairs (a_i in A, b_i in B)
// from
//   * the silhouettes, resampled at even arc length and aligned in the same direction of travel
//     (mirror poses: order-preserving nearest alignment by dynamic time warping; two pictures:
//     best cyclic shift, then each sample refined along the dense flow);
//   * feature blocks on the silhouette and the region boundaries inside the moving part,
//     described by Tchebichef moments and matched under their spatial structure; a matched
//     block's samples are carried to its twin by an orientation-preserving similarity;
//   * a dense registration of A with B (OpenCV's DIS optical flow) on a grid inside the character
//     (for two pictures only where the forward and backward flows agree, `flow_check`); for a
//     mirrored part, coarse to fine: DIS refines a smooth, fold-free pre-alignment that moves
//     the part's inside as one layout (a turned face's features slide across it), kept when it
//     overlays B on A better than DIS alone;
//   * identity anchors outside the moving part (a ring around the character, and the
//     character's own pixels outside the part), so that the rest stays still;
//   * when both poses carry a face (KeyPoses::face_a, face_b): its 68 landmarks, landmark k of A
//     paired with landmark k of B, as strong anchors. For mirror poses they, with the
//     silhouette's partners, give the smooth fold-free pre-alignment that DIS refines (the
//     eyes, nose and mouth slide across the face as one layout); in both modes the flow inside
//     the face, and for mirror poses the feature blocks, are kept only where they agree with
//     that landmark field.
// Finally anchors whose straight paths cross others are removed, most-crossing first: two
// anchors that swap sides fold the field: orientation must be kept. Landmark anchors go last:
// the weaker anchors that cross them are dropped first.

#include <optional>
#include <string>
#include <vector>

#include "charanim/contour/contour.hpp"
#include "charanim/core/anchors.hpp"
#include "charanim/correspond/block_matching.hpp"
#include "charanim/correspond/feature_blocks.hpp"
#include "charanim/correspond/keypose.hpp"

namespace charanim {

struct CorrespondOptions {
  double spacing = 4.0;        // arc length between contour samples, pixels
  FeatureBlockOptions blocks;  // feature block selection and descriptors
  double block_weight = 2.0;   // confidence of block anchors (silhouette anchors have 1)
  // Dense anchors from DIS optical flow. Off: the paper's anchors only (silhouette and blocks).
  bool use_flow = true;
  // Two pictures: keep only the flow whose forward and backward estimates agree (a disagreement
  // is mostly an occlusion, and the flow there is wrong). Mirror poses never check.
  bool flow_check = true;
  double flow_weight = 0.5;  // confidence of flow anchors
  // Mirror poses with a moving part (not the whole character, not a detected face): a
  // pre-alignment candidate, the part's inside moved by the one translation that best lays B's
  // inner detail on A's while the silhouette stays on its partners (the features of a turned
  // face slide across it); kept only when its registration overlays B on A better than DIS
  // alone, and then feature blocks that disagree with that registration are left out.
  bool mirror_interior_shift = true;
  bool remove_crossings = true;  // drop anchors whose paths cross (most-crossing first)
  std::optional<std::string> validate() const;
};

enum class AnchorSource : int { silhouette, block, flow, ring, still, handle, landmark };
constexpr int kAnchorSources = 7;  // the number of AnchorSource values
const char* to_string(AnchorSource source);

struct Correspondence {
  Anchors anchors;
  std::vector<AnchorSource> source;  // per anchor
  std::vector<Contour> contours_a;   // [0] = silhouette, then region boundaries in the part
  std::vector<Contour> contours_b;
  std::vector<FeatureBlock> blocks_a;
  std::vector<FeatureBlock> blocks_b;
  BlockMatching matching;
  int removed_crossing = 0;  // anchors dropped because their paths crossed
  int flow_candidates = 0;   // flow grid points tried
};

// Anchors A → B. `regions_a` / `regions_b` are the extraction's region label maps (CV_32SC1,
// may be empty); in mirror mode `regions_b` is ignored and A's labels are mirrored.
Correspondence correspond(const KeyPoses& poses, const cv::Mat& regions_a, const cv::Mat& regions_b,
                          const CorrespondOptions& options = {});

// Number of pairs of anchors whose straight paths a → b cross (proper intersections).
long long count_crossing_paths(const Anchors& anchors);

}  // namespace charanim
