#pragma once
// Conversions between Python objects and the library's: numpy arrays and pictures, config dicts
// and the JSON of `--save-config`, JSON reports and dicts. Every function needs the GIL.

#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <opencv2/core.hpp>

#include "charanim/core/image.hpp"

namespace charanim::python {
namespace py = pybind11;

// A numpy uint8 array, H×W×3 BGR, H×W×4 BGRA (straight alpha) or H×W grey, as an Image of its
// own (copied). Throws Error(input) saying what is wrong: no numpy array, empty, another dtype,
// another channel count.
Image image_from_array(const py::handle& array);

// An 8-bit cv::Mat of 1, 3 or 4 channels as a numpy array (H×W or H×W×C) that keeps the Mat's
// buffer alive: no copy.
py::array array_from_mat(cv::Mat mat);

// An Image as image_from_array() takes it: BGR, or BGRA when it has an alpha.
py::array array_from_image(const Image& image);

// A config dict (None: empty) as JSON text for apply_config_json(). numpy scalars and arrays
// are taken as their Python values, paths as strings. Throws Error(usage) naming the key for
// what JSON cannot hold: NaN and infinities, keys that are not strings, other types.
std::string config_json(const py::handle& config);

// JSON text as Python objects (dicts in the text's key order).
py::object from_json(const std::string& text);

}  // namespace charanim::python
