#pragma once
// What `charanim studio` draws over the picture: the shared stages' results (pipeline/prepare.hpp,
// the same ones `charanim inspect` pictures) as JSON.

#include <string>

#include "charanim/pipeline/prepare.hpp"

namespace charanim::cli {

// {"width", "height", "matte": {"source", "box", "outline"}, "part": {"kind", "reason",
// "detector", "box", "outline", "axis"}, "face": null | {"box", "landmarks"}, "anchors"}: boxes
// as [x, y, w, h], outlines as lists of polygons of [x, y] points, in the picture's pixels.
std::string inspect_json(const Preparation& prep);

}  // namespace charanim::cli
