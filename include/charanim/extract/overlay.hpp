#pragma once
// A picture of what extraction found, for looking: the Chan–Vese regions inside the character
// tinted one colour each, the rest of the picture dimmed, the box that started GrabCut (yellow),
// and the matte's outline (alpha ≥ 128, white over black).

#include <opencv2/core.hpp>

#include "charanim/core/image.hpp"
#include "charanim/extract/extract.hpp"

namespace charanim {

// CV_8UC3 at the picture's size.
cv::Mat extraction_overlay(const Image& image, const Matte& matte);

}  // namespace charanim
