#pragma once
// The animate job from the shared stages on, for each way into it: a picture file
// (animate_file) and a picture in memory (animate_image). Internal to the pipeline.

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "charanim/io/animation_writer.hpp"
#include "charanim/pipeline/prepare.hpp"

namespace charanim {

// Opens the destination of the frames for their spec; empty = the encoder of the output file.
using WriterFactory = std::function<std::unique_ptr<AnimationWriter>(const AnimationSpec&)>;
// Runs the shared stages (the picture read first, when it is a file) and fills their part of
// the report.
using PrepareStages = std::function<Preparation(AnimateReport&)>;

// Checks the options, runs `prepare`, fits and renders. The frames go to the writer `make_writer`
// opens, as they would go to PNG frames (the plate's transparency decided as for PNG), or, with
// no factory, into `output` in its format. `input_name` is the report's input path. Throws
// charanim::Error.
AnimateReport animate_prepared(const std::string& input_name, const std::filesystem::path& output,
                               const WriterFactory& make_writer, const AnimateOptions& options,
                               Progress& progress, const PrepareStages& prepare);

}  // namespace charanim
