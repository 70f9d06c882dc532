#pragma once
// Contour feature blocks (paper §5.2): runs of contour samples around curvature extrema, scored
// by curvature × dissimilarity to neighbouring blocks, described by Tchebichef moments of the
// image patch around the block; the top few (five in the paper) are kept, with non-maximum
// suppression.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "charanim/contour/contour.hpp"

namespace charanim {

struct FeatureBlockOptions {
  int keep = 5;                 // blocks kept per part (the paper's five)
  double block_length_px = 24;  // arc length of a block (samples around the extremum)
  double suppression_px = 20;   // no two kept blocks closer than this (centre to centre)
  std::optional<std::string> validate() const;
};

struct FeatureBlock {
  int contour = 0;                  // index into the contour list
  int centre = 0;                   // sample index of the curvature extremum
  int first = 0;                    // first sample of the run (indices wrap around)
  int count = 0;                    // samples in the run
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // the curvature extremum (x, y): the
                                    // centre sample moved along the contour by the parabolic
                                    // vertex of |κ| (at most half a sample), so that positions
                                    // do not snap to the sampling (sub-pixel block matching)
  double curvature = 0;             // κ at the centre (signed)
  double dissimilarity = 0;         // mean descriptor distance to neighbouring candidates
  double score = 0;                 // |κ| × dissimilarity
  Eigen::MatrixXd moments;          // Tchebichef moments of the grey patch (normalised)
};

// Tchebichef descriptor of the grey patch centred at `centre`: moments up to order 6 of the
// 32 × 32 patch (replicated border), with the patch's mean removed and its moment vector scaled
// to unit norm so that brightness and contrast do not matter. `grey` is CV_8UC1 or CV_32FC1.
Eigen::MatrixXd patch_descriptor(const cv::Mat& grey, const Eigen::Vector2d& centre);

// Euclidean distance between two descriptors; with `mirror_b`, b is first replaced by the
// moments of its mirrored patch ((−1)^p T_pq).
double descriptor_distance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, bool mirror_b);

// Candidate blocks at the curvature extrema of every contour (evenly sampled at `spacing`
// pixels), scored, suppressed and sorted best first; at most options.keep are returned.
std::vector<FeatureBlock> select_feature_blocks(const std::vector<Contour>& contours,
                                                double spacing, const cv::Mat& grey,
                                                const FeatureBlockOptions& options);

}  // namespace charanim
