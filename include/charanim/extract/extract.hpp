#pragma once
// Character extraction (paper §4): level-set-based GrabCut.
//
//  1. Chan–Vese regions (chan_vese.hpp) on a small copy of the picture (`region_size`).
//  2. The character regions (character_regions.hpp): background = the phase that dominates the
//     border; the character = the best-scoring group of the other regions. Their box starts
//     GrabCut with no user input (the paper's own start, `choose_box` off) — or, with
//     `choose_box`, one of up to six candidate boxes: the box of the regions chosen with a
//     stricter score ratio (`regions.strict_select_ratio`), two boxes centred in the frame (3 %
//     and 15 % in from it), the 3 % one open at the bottom (a subject cut off by the picture's
//     bottom edge) and the first `proposals.count` edge-box proposals (edge_proposals.hpp: boxes
//     that enclose whole edge contours, padded; a drawn character apart from a second distinct
//     thing beside it), each tried with a quick GrabCut on a small copy (`choice_size`); a matte
//     under 5 % of the picture is no candidate. The one whose character and background are most
//     distinct in colour and whose character touches the frame least (the bottom edge at half
//     weight) is kept (`box_score` in extract.cpp), a proposal only when it scores a margin
//     better than the others. The frame's boxes are tried side by side with the regions being
//     found, the others once they are; every quick pass starts from the seed, so the matte does
//     not depend on the number of threads.
//  3. Constraints (grabcut_refine.hpp): eroded region interiors are definite foreground, the
//     outside of the box definite background; GrabCut runs again at `working_size`, started
//     from the chosen box's quick GrabCut (coarse-to-fine).
//  4. Full size (soft_alpha.hpp): the matte is upsampled and a guided filter over the full-size
//     picture snaps it to the picture's edges and gives it a soft band.
//
// Shortcuts: an input with a meaningful alpha channel is used as is; a user rectangle replaces
// the box of step 2, a user mask replaces steps 2–3's seeds.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "charanim/core/image.hpp"
#include "charanim/extract/chan_vese.hpp"
#include "charanim/extract/character_regions.hpp"
#include "charanim/extract/edge_proposals.hpp"
#include "charanim/extract/grabcut_refine.hpp"
#include "charanim/extract/soft_alpha.hpp"

namespace charanim {

// One box the box choice tried: its kind (as ExtractSummary::box_from names them), the box at
// full size and box_score of its quick GrabCut (higher is better; -inf when GrabCut kept too
// little to score). A proposal's score is before its margin (ExtractOptions::proposals).
struct BoxCandidate {
  std::string kind;
  cv::Rect box;
  double score = 0;
};

struct ExtractSummary {
  int phases = 0;              // Chan–Vese phases that hold pixels (at most 2^split_depth)
  int regions = 0;             // regions (connected, not specks)
  int character_regions = 0;   // regions chosen as the character
  cv::Rect working_box;        // the box that started GrabCut, at full size
  int box_candidates = 0;      // boxes tried (choose_box), 0 when only the regions' box was used
  std::vector<BoxCandidate> candidates;  // those boxes, in the order that breaks score ties
  std::string box_from;        // which candidate won (empty: no choice): "strict-regions",
                               // "centred", "open-bottom", "edge-box", or "regions" when no
                               // candidate gave a matte worth scoring
  double regions_ms = 0;       // Chan–Vese + region choice, side by side with the box candidates' quick GrabCuts
  double grabcut_ms = 0;       // the working-size GrabCut (and its first pass when no box choice ran)
  double refine_ms = 0;  // full size: upsampling, the band GrabCut (grabcut.band) and soft alpha
  double total_ms = 0;         // the whole extraction
};

struct Matte {
  cv::Mat alpha;           // CV_8UC1, full size, soft edge
  cv::Mat regions;         // CV_32SC1 Chan–Vese region labels inside the character (0 = none);
                           // empty for the alpha-channel shortcut
  cv::Rect box;            // bounding box of the character (alpha ≥ 128)
  std::string source;      // "alpha-channel", "level-set-grabcut", "user-rect" or "user-mask"
  ExtractSummary summary;  // what the stage did and how long it took
};

struct ExtractOptions {
  int working_size = 320;            // long side, in pixels, at which GrabCut runs
  int region_size = 200;             // long side, in pixels, at which Chan–Vese runs
  int split_depth = 2;               // Chan–Vese two-phase splitting levels (2^depth phases at most)
  bool choose_box = true;            // try other boxes beside the regions' box, keep the best (off: the paper's)
  int choice_size = 200;             // long side, in pixels, of the quick GrabCuts that choose it
  ChanVeseOptions chan_vese;         // level set parameters
  CharacterRegionOptions regions;    // which regions are the character
  EdgeProposalOptions proposals;     // the edge-box proposals among the candidate boxes
  GrabCutRefineOptions grabcut;      // GrabCut passes
  SoftAlphaOptions soft;             // the soft band at full size
  std::optional<cv::Rect> hint_rect; // user rectangle around the character (full-size pixels)
  cv::Mat hint_mask;                 // user mask (CV_8U, full size): ≥ 128 = character, else background
  std::uint64_t seed = 1;            // seed for GrabCut's k-means
  std::optional<std::string> validate() const;
};

// The boxes of the faces found in the picture (full-size pixels, best first, e.g. from
// face/landmarks.hpp's detect_faces), asked for once, when the Chan–Vese regions are found: a
// caller can find them meanwhile on a thread of its own.
using FaceBoxes = std::function<std::vector<cv::Rect2d>()>;

// Finds the character. The first of `faces` (when given and not empty) guides it: a person's
// box grown from the face (the hair above, the shoulders beside, the body below to the picture's
// bottom) is one more box candidate ("face"), a box that cuts the face's core off is none, and
// the core is definite character in GrabCut. Throws Error(nothing_to_animate) when the picture
// has none (uniform, fully transparent, or nothing stands out from its border), Error(input) for
// a hint that does not fit the picture; rethrows what `faces` throws.
Matte extract_character(const Image& image, const ExtractOptions& options = {},
                        const FaceBoxes& faces = {});

// Parses "x,y,w,h" (integers, w and h > 0). Throws Error(usage) naming the problem.
cv::Rect parse_rect(const std::string& text);

}  // namespace charanim
