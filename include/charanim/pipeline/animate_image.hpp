#pragma once
// `animate` on a picture in memory (the Python module's way in): animate_file()'s stages from an
// Image instead of a file. The frames go to a FrameSink, each as the PNG frames of animate_file()
// hold it, or into an output file as animate_file() writes it.

#include <filesystem>
#include <functional>

#include <opencv2/core.hpp>

#include "charanim/core/image.hpp"
#include "charanim/core/progress.hpp"
#include "charanim/pipeline/animate.hpp"

namespace charanim {

// Receives the frames in order. Each frame is a buffer of its own, which the sink may keep.
using FrameSink = std::function<void(const cv::Mat& frame)>;

// Throws Error(input) when `image` is no picture read() would return: empty, its alpha of
// another size, or more pixels than read.max_pixels.
void check_image(const Image& image, const ReadOptions& read);

// Animates `image`, handing every frame to `sink`: CV_8UC3 BGR, or CV_8UC4 BGRA (straight
// alpha) when the plate is transparent, which a picture's own transparency keeps as in PNG
// frames. The memory budget counts the frames as kept. The report's input and output paths are
// empty and its output format is "frames". Throws charanim::Error.
AnimateReport animate_image(const Image& image, const FrameSink& sink,
                            const AnimateOptions& options, Progress& progress);

// Animates `image` into `output` (its format from options.format or the extension) as
// animate_file() writes it. Throws charanim::Error.
AnimateReport animate_image(const Image& image, const std::filesystem::path& output,
                            const AnimateOptions& options, Progress& progress);

}  // namespace charanim
