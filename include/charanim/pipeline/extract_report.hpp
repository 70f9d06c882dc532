#pragma once
// The `extract` report (`charanim extract --report`, the Python module's extract()): how the
// character's matte was found — its box and the boxes tried, regions, phases, timings, faces.

#include <string>

#include "charanim/core/image.hpp"
#include "charanim/extract/extract.hpp"
#include "charanim/pipeline/face_reader.hpp"

namespace charanim {

// Pretty-printed JSON of the extraction of `image` (read from `input_path`, empty for a picture in
// memory, in `read_ms`) into `matte`, with the faces `faces` gave it.
std::string extract_report_json(const std::string& input_path, const Image& image,
                                const Matte& matte, FaceReader& faces, double read_ms);

}  // namespace charanim
