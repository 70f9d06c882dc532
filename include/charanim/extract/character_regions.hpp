#pragma once
// Which Chan–Vese regions are the character (paper §4: "the bounding box of all these regions
// is then used by GrabCut").
//
// The rule, on the working-size picture:
//  1. Regions are the 8-connected components of the phase map; specks (< `min_region_fraction`
//     of the picture) are left undecided.
//  2. Boundary connectivity (Zhu, Liang, Wei & Sun, "Saliency optimization from robust
//     background detection", CVPR 2014) on the region graph: geodesic colour distances between
//     adjacent regions (steps below `geodesic_clip` free) give each region a soft spanning area
//     and a soft frame length, BndCon = length / √area (bottom frame pixels count 0.3: people
//     and statues are often cut by the bottom of a photo), and a background probability
//     w_bg = 1 − exp(−BndCon² / 2σ_b²). Background = the phase that covers most of the frame, in
//     its regions that touch the frame, plus any region with BndCon > `background_contact`, plus
//     any region of any phase that runs along two of the top, left and right sides of the frame
//     (frame pixels of that side / √area > `side_contact` on each; a busy background splits
//     into several phases, and a character is rarely cut by two of those sides, more often by
//     the bottom).
//  3. Every other region gets a character score
//        ( ½ · mean prior + ½ · background-weighted contrast (Zhu et al. Eq. 5, normalised) )
//        × (½ + ½ · Gaussian centre prior) × (1 − w_bg)
//     with the per-pixel prior = w_c · colour distinctness (1 − exp(−d² / 2σ²), d = Lab distance
//     to the nearest background colour cluster: k-means over the background regions and the
//     top/left/right band, small clusters dropped) + w_s · saliency (OpenCV contrib's
//     fine-grained static saliency, normalised).
//  4. Regions whose score is at least `select_ratio` × the best score and `min_score`, and
//     whose area is at least `min_candidate_fraction`, are candidates. Candidates within
//     `link_distance` of each other are joined; the joined group with the largest score × area
//     (the large central component) is the character. Its bounding box, padded, starts GrabCut.
//  5. The same choice with `strict_select_ratio` gives `strict_box`: on a picture with a second
//     distinct thing beside the character (a lit rock face behind a pasted cartoon) the loose
//     choice takes both in, the strict one only the most character-like regions. The box choice
//     (extract.hpp) tries both boxes and keeps the one whose quick GrabCut separates best. Where
//     the rock is as character-like as the character, both choices hold it; an edge-box
//     proposal (edge_proposals.hpp) may hold the character alone.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace charanim {

struct CharacterRegionOptions {
  double min_region_fraction = 0.001;  // components smaller than this share of the picture are specks
  int border_clusters = 8;             // k-means clusters of the border colours
  double border_band = 0.03;           // border band (share of the short side) sampled for them
  double colour_sigma = 14.0;          // σ of the colour distinctness, in Lab units
  double colour_weight = 0.75;         // w_c
  double saliency_weight = 0.25;       // w_s
  double centre_sigma = 0.35;          // σ of the centre prior, as a share of width / height
  double select_ratio = 0.45;          // candidate: score ≥ this × the best score
  double strict_select_ratio = 0.65;   // the same choice, this ratio: one more candidate box
  double min_score = 0.2;              // candidate: score ≥ this
  double min_candidate_fraction = 0.003; // candidate: area ≥ this share of the picture
  double link_distance = 0.015;        // candidates nearer than this share of the long side join
  double phase_contact = 0.2;          // border-phase regions with BndCon above this are background
  double side_contact = 0.0;           // > 0: a region running along two of the top/left/right sides (frame pixels / √area above this on each) is background; 0 = rule off (0.1 measured: composites better, masks worse)
  double background_contact = 1.2;     // any region with BndCon above this is background
  double contact_sigma = 1.0;          // σ_b of the background probability 1 − exp(−BndCon² / 2σ_b²)
  double geodesic_sigma = 10.0;        // σ_clr of the geodesic spanning weights, Lab units
  double geodesic_clip = 7.0;          // colour steps below this (Lab) cost nothing on a geodesic path
  double contrast_spatial_sigma = 0.25;// σ_spa of the contrast's spatial weights, share of the diagonal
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
