#pragma once
// Bilinear sampling of dense fields (conventions of core/image.hpp: pixel centres at integers).

#include <opencv2/core.hpp>

namespace charanim {

// Samples a CV_32FC2 field bilinearly at (x, y), replicating the border.
cv::Vec2f sample_field(const cv::Mat& field, float x, float y);

}  // namespace charanim
