#pragma once
// Which Chan–Vese regions are the character (paper §4: "the bounding box of all these regions
// is then used by GrabCut").
//
// The rule, on the working-size picture:
//  1. Regions are the 8-connected components of the phase map; specks (under 0.1 % of the
//     picture) are left undecided.
//  2. Boundary connectivity (Zhu, Liang, Wei & Sun, "Saliency optimization from robust
//     background detection", CVPR 2014) on the region graph: geodesic colour distances between
//     adjacent regions (small steps free) give each region a soft spanning area and a soft frame
//     length, BndCon = length / √area (bottom frame pixels count 0.3: people and statues are
//     often cut by the bottom of a photo), and a background probability
//     w_bg = 1 − exp(−BndCon² / 2σ_b²). Background = the phase that covers most of the frame, in
//     its regions that touch the frame, plus any region strongly connected to the frame.
//  3. Every other region gets a character score
//        ( ½ · mean prior + ½ · background-weighted contrast (Zhu et al. Eq. 5, normalised) )
//        × (½ + ½ · Gaussian centre prior) × (1 − w_bg)
//     with the per-pixel prior = w_c · colour distinctness (1 − exp(−d² / 2σ²), d = Lab distance
//     to the nearest background colour cluster: k-means over the background regions and the
//     top/left/right band, small clusters dropped) + w_s · saliency (OpenCV contrib's
//     fine-grained static saliency, normalised).
//  4. Regions whose score is at least `select_ratio` × the best score (and an absolute floor),
//     and that are not specks, are candidates. Candidates close to each other are joined; the
//     joined group with the largest score × area (the large central component) is the
//     character. Its bounding box, padded, starts GrabCut.
//  5. The same choice with `strict_select_ratio` gives `strict_box`: on a picture with a second
//     distinct thing beside the character the loose choice takes both in, the strict one only
//     the most character-like regions. The box choice (extract.hpp) tries both boxes and keeps
//     the one whose quick GrabCut separates best; an edge-box proposal (edge_proposals.hpp) may
//     hold the character alone where both choices hold the other thing too.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace charanim {

struct CharacterRegionOptions {
  double select_ratio = 0.45;         // candidate: score ≥ this × the best score
  double strict_select_ratio = 0.65;  // the same choice, this ratio: one more candidate box
  std::optional<std::string> validate() const;
};

struct RegionInfo {
  int label = 0;             // label in `CharacterRegions::components`
  int phase = 0;             // Chan–Vese phase it belongs to
  int area = 0;              // pixels
  cv::Rect box;              // bounding box
  double border_contact = 0; // boundary connectivity BndCon (see above)
  double score = 0;          // character score (0 for background and specks)
  bool background = false;   // part of the border's phase, touching the border
  bool character = false;    // chosen as part of the character
};

struct CharacterRegions {
  cv::Mat components;             // CV_32S, 1 … n: connected regions of equal phase (0 = speck)
  std::vector<RegionInfo> info;   // info[i] describes label i + 1
  cv::Mat prior;                  // CV_32F per-pixel character prior in [0,1]
  cv::Mat character;              // CV_8U, 255 on the chosen regions
  cv::Mat background;             // CV_8U, 255 on the background regions
  cv::Rect box;                   // bounding box of `character` (empty: none found)
  cv::Rect strict_box;            // the same rule with `strict_select_ratio` (empty: none)
  int background_phase = 0;       // the phase that dominates the border
};

// `bgr` is the working-size picture (CV_8UC3), `phases` its Chan–Vese phase map (CV_32S).
CharacterRegions find_character_regions(const cv::Mat& bgr, const cv::Mat& phases,
                                        const CharacterRegionOptions& options);

}  // namespace charanim
