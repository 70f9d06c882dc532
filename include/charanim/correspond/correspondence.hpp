#pragma once
// The correspondence stage (paper §5.2; DESIGN step 3): weighted anchor pairs (a_i in A, b_i in B)
// from
//   * the silhouettes, resampled at even arc length and aligned in the same direction of travel
//     (mirror poses: order-preserving nearest alignment by dynamic time warping; two pictures:
//     best cyclic shift, then each sample refined along the dense flow);
//   * feature blocks on the silhouette and the region boundaries inside the moving part,
//     described by Tchebichef moments and matched under their spatial structure; a matched
//     block's samples are carried to its twin by an orientation-preserving similarity;
//   * a dense registration of A with B (OpenCV's DIS optical flow) on a grid inside the character
//     (optionally only where the forward and backward flows agree, `flow_check`); in mirror mode,
//     coarse to fine: DIS refines a smooth, fold-free pre-alignment (the silhouette's best
//     sliding, then demons on the luminance), since the displacements between A and its mirror
//     are often too large for DIS alone; and, for a mirrored part, the part's inside moved as
//     one layout (a turned face's features slide across it), judged the same way;
//   * identity anchors outside the moving part (a ring around the character, and the
//     character's own pixels outside the part), so that the rest stays still.
// Finally anchors whose straight paths cross others are removed, most-crossing first: two
// anchors that swap sides fold the field (DESIGN "Orientation must be kept").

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
  double spacing = 4.0;               // arc length between contour samples, pixels
  int min_samples = 64;               // at least this many silhouette samples
  int max_samples = 1200;             // at most this many
  int smoothing_radius = 2;           // moving-average radius on traced contours
  double min_region_perimeter = 40;   // region boundaries shorter than this are ignored, pixels
  FeatureBlockOptions blocks;         // feature block selection and descriptors
  BlockMatchOptions matching;         // block matching (mirror awareness is set from the key poses)
  double max_block_rotation = 0.5;    // |rotation| of a block's carrying similarity, radians
  double block_weight = 2.0;          // confidence of block anchors
  bool use_flow = true;               // dense anchors from DIS optical flow
  int flow_step = 8;                  // grid step of flow anchors, pixels
  // Keep only the flow whose forward and backward estimates agree (within flow_consistency_px):
  // for a second picture (`flow_check`), where a disagreement is mostly an occlusion and the
  // flow there is wrong (two-pose mean EPE on ../shared/data/twopose 2.373 px with the check,
  // 2.489 without); not for mirror poses (`mirror_flow_check`), where features that trade places
  // under the mirror make DIS forward and backward settle on different matches, each of which
  // still overlays B on A well, and dropping them leaves those places to the smooth shape field
  // (mirror-mode median ghosting ratio over ../shared/data 0.797 without the check, 0.920 with
  // it; `tools/evaluate_animation mirror`).
  bool flow_check = true;
  bool mirror_flow_check = false;
  double flow_consistency_px = 1.0;   // forward–backward disagreement allowed, pixels
  double flow_weight = 0.5;           // confidence of flow anchors
  double flow_block_clearance = 1.5;  // no flow anchor within this × block length of a moved block
  // Mirror poses: DIS runs on A against B pre-aligned by a coarse, smooth, fold-free map (the
  // silhouette's best sliding refined by demons on the luminance), and its residual is composed
  // with it. The pre-alignment is dropped when it does not overlay B on A clearly better, and
  // the composed flow replaces DIS alone only when it overlays B on A better over the character.
  // Off by default since the flow is no longer filtered by the forward–backward check: DIS alone
  // then gives the better fields (mirror-mode median ghosting ratio over ../shared/data 0.807
  // without it, 0.813 with it, both at LOESS bandwidth 1.0), and the demons and a second
  // registration are saved.
  bool mirror_prealign = false;
  double prealign_sigma = 0.12;  // smoothing width of that map, × the part's larger side
  // Mirror poses with a moving part (not the whole character): a further pre-alignment
  // candidate, the part's inside moved by the one translation that best lays B's inner detail on
  // A's while the silhouette stays on its partners (the features of a turned face slide across
  // it); kept, like the others, only when its registration overlays B on A better than DIS
  // alone, and then feature blocks matched against that registration are left out (and DIS's
  // flow anchors are kept near the blocks that stay). The bundled boy's head turns with it
  // (ghosting ratio 0.86 → 0.53).
  bool mirror_interior_shift = true;
  // Also on heads grown from a detected face. Off: over ../shared/data (measured before hole
  // filling was on by default) it changes one picture,
  // the woman doctor (ratio 1.395 → 0.587), which moves the median ghosting ratio of
  // `tools/evaluate_animation mirror` to ERBF 0.789 / RBF 0.786, so that circular RBFs would no
  // longer trail ERBF there (0.798 / 0.809 without it).
  bool interior_shift_face_heads = false;
  // Mirror poses: leave out feature blocks that disagree with the dense registration by more
  // than half a block length also when DIS alone registered them (a block paired with its own
  // mirrored twin). Off: over ../shared/data it lowers the median ghosting ratio of
  // `tools/evaluate_animation mirror` from 0.798 to 0.779 (the woman doctor 1.395 → 0.569, Messi
  // 1.075 → 0.980, Grace Hopper 0.615 → 0.528), but circular RBFs gain more (0.809 → 0.775),
  // so that they would no longer trail ERBF there.
  bool mirror_block_flow_filter = false;
  double interior_margin = 0.1;  // that inside keeps this far from the part's edge, × its size
  double ring_distance = 0.12;   // identity ring distance outside the character, × part size
  double ring_spacing = 12.0;    // arc length between ring samples, pixels
  double ring_weight = 0.5;      // confidence of ring anchors
  double still_spacing = 16.0;   // grid step of identity anchors on the character outside the part
  double still_weight = 0.5;     // their confidence
  bool remove_crossings = true;  // drop anchors whose paths cross (most-crossing first)
  std::optional<std::string> validate() const;
};

enum class AnchorSource : int { silhouette, block, flow, ring, still, handle };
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
