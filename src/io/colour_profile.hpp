#pragma once
// Colour management on reading: a picture's pixels in its embedded ICC profile's colour space are
// converted to sRGB with Little CMS (perceptual intent), so that every output, which is written
// as sRGB, looks like the input in a colour-managed viewer. No profile: sRGB assumed.

#include <optional>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

namespace charanim::detail {

// Converts `bgr` (CV_8UC3, in place) from the colour space of the ICC profile `icc` to sRGB.
// An RGB profile converts the colours, a grey one the (equal) channels as grey; a profile of
// another colour space (CMYK, Lab) is not the pixels' and is left aside, and one that names itself
// sRGB leaves the pixels as they are. Throws Error(input) with `what` before the message when the
// profile cannot be read.
void convert_to_srgb(cv::Mat& bgr, std::string_view icc, const std::string& what);

// An ICC profile of an RGB space given by its primaries and white point (CIE xy) with the sRGB
// tone curve (IEC 61966-2-1), for HEIF's nclx colour boxes. nullopt when Little CMS refuses them.
std::optional<std::string> rgb_profile(const double primaries_xy[6], const double white_xy[2]);

}  // namespace charanim::detail
