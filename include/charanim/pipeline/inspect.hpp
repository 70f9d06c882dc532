#pragma once
// `charanim inspect`: pictures of every stage up to the anchors, because the correspondence stage
// is debugged by looking: regions, contours, feature blocks with scores, matched pairs between A
// and B side by side, anchors with their displacement arrows.

#include <filesystem>
#include <vector>

#include "charanim/core/progress.hpp"
#include "charanim/pipeline/animate.hpp"

namespace charanim {

// Writes into `dir` (made when it does not exist): 1-matte.png (the matte and the part; when
// landmarks were read also the face box, the 68 points, the mirror axis, the head's outline and
// its seam), 2-regions.png, 3-blocks.png, 4-matches.png, 5-anchors.png, 6-poses.png. Returns the
// paths written.
std::vector<std::filesystem::path> inspect_file(const std::filesystem::path& input,
                                                const std::filesystem::path& dir,
                                                const AnimateOptions& options, Progress& progress);

}  // namespace charanim
