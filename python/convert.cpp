#include "convert.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

namespace charanim::python {
namespace {

using json = nlohmann::ordered_json;

constexpr int kMaxConfigDepth = 32;  // a config is four levels deep; deeper is a cycle or a mistake

std::string type_name(const py::handle& value) {
  return py::str(py::type::handle_of(value).attr("__name__"));
}

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

[[noreturn]] void bad_image(const std::string& what) {
  throw Error(ErrorCode::input, "cannot use the image: " + what);
}

// The channel count of an H×W (1), H×W×1, H×W×3 or H×W×4 uint8 array; Error(input) otherwise.
int image_channels(const py::array& a) {
  if (a.size() == 0) bad_image("it is empty (shape " + shape_text(a) + ")");
  if (a.dtype().kind() != 'u' || a.dtype().itemsize() != 1) {
    bad_image("its dtype is " + std::string(py::str(a.dtype())) +
              "; pictures are uint8 (8 bits per channel)");
  }
  if (a.ndim() != 2 && a.ndim() != 3) {
    bad_image("its shape is " + shape_text(a) +
              "; pictures are H×W×3 (BGR), H×W×4 (BGRA) or H×W (grey)");
  }
  const int channels = a.ndim() == 2 ? 1 : static_cast<int>(a.shape(2));
  if (channels != 1 && channels != 3 && channels != 4) {
    bad_image("it has " + std::to_string(channels) +
              " channels; pictures are H×W×3 (BGR), H×W×4 (BGRA) or H×W (grey)");
  }
  if (a.shape(0) > std::numeric_limits<int>::max() || a.shape(1) > std::numeric_limits<int>::max())
    bad_image("its shape " + shape_text(a) + " is too large");
  return channels;
}

[[noreturn]] void bad_config(const std::string& where, const std::string& what) {
  throw Error(ErrorCode::usage,
              where.empty() ? "config: " + what : "config: '" + where + "' " + what);
}

json config_value(const py::handle& value, const std::string& where, int depth);

json config_integer(const py::handle& value, const std::string& where) {
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
  if (overflow == 0 && !(v == -1 && PyErr_Occurred())) return v;
  PyErr_Clear();
  if (overflow > 0) {
    const unsigned long long u = PyLong_AsUnsignedLongLong(value.ptr());
    if (!(u == static_cast<unsigned long long>(-1) && PyErr_Occurred())) return u;
    PyErr_Clear();
  }
  bad_config(where, "is out of range");
}

json config_number(const py::handle& value, const std::string& where) {
  const double v = PyFloat_AsDouble(value.ptr());
  if (v == -1.0 && PyErr_Occurred()) throw py::error_already_set();
  if (!std::isfinite(v))
    bad_config(where, "must be a finite number, got " + std::string(py::repr(value)));
  return v;
}

json config_object(const py::handle& value, const std::string& where, int depth) {
  json out = json::object();
  for (const auto& [key, item] : py::dict(py::reinterpret_borrow<py::object>(value))) {
    if (!PyUnicode_Check(key.ptr())) {
      bad_config(where, "has a key that is not a string: " + std::string(py::repr(key)));
    }
    const std::string name = py::str(key);
    out[name] = config_value(item, where.empty() ? name : where + "." + name, depth + 1);
  }
  return out;
}

json config_value(const py::handle& value, const std::string& where, int depth) {
  if (depth > kMaxConfigDepth) bad_config(where, "is nested too deeply");
  PyObject* p = value.ptr();
  if (value.is_none()) return nullptr;
  if (PyBool_Check(p)) return p == Py_True;
  if (PyLong_Check(p)) return config_integer(value, where);
  if (PyFloat_Check(p)) return config_number(value, where);
  if (PyUnicode_Check(p)) return std::string(py::str(value));
  if (PyDict_Check(p)) return config_object(value, where, depth);
  if (PyList_Check(p) || PyTuple_Check(p)) {
    json out = json::array();
    for (const py::handle item : value) out.push_back(config_value(item, where, depth + 1));
    return out;
  }
  if (py::hasattr(value, "__fspath__")) {
    return config_value(py::module_::import("os").attr("fspath")(value), where, depth + 1);
  }
  // numpy scalars and arrays: their Python values.
  if (py::hasattr(value, "tolist")) return config_value(value.attr("tolist")(), where, depth + 1);
  bad_config(where, "is a " + type_name(value) + ", which a config cannot hold");
}

}  // namespace

Image image_from_array(const py::handle& array) {
  if (!py::isinstance<py::array>(array)) {
    bad_image("it is a " + type_name(array) +
              ", not a numpy array (H×W×3 BGR or H×W×4 BGRA, uint8)");
  }
  const py::array a = py::reinterpret_borrow<py::array>(array);
  const int channels = image_channels(a);
  // A C-contiguous copy only when the array is not (a view, a slice).
  const auto dense = py::array_t<std::uint8_t, py::array::c_style>::ensure(a);
  if (!dense) throw py::error_already_set();
  const cv::Mat pixels(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC(channels),
                       const_cast<std::uint8_t*>(dense.data()));
  Image image;
  switch (channels) {
    case 1:
      cv::cvtColor(pixels, image.bgr, cv::COLOR_GRAY2BGR);
      break;
    case 3:
      image.bgr = pixels.clone();
      break;
    default:
      cv::cvtColor(pixels, image.bgr, cv::COLOR_BGRA2BGR);
      cv::extractChannel(pixels, image.alpha, 3);
  }
  return image;
}

py::array array_from_mat(cv::Mat mat) {
  CHARANIM_ASSERT(mat.depth() == CV_8U && !mat.empty());
  auto* owner = new cv::Mat(std::move(mat));
  const py::capsule base(owner, [](void* p) { delete static_cast<cv::Mat*>(p); });
  const auto rows = static_cast<py::ssize_t>(owner->rows),
             cols = static_cast<py::ssize_t>(owner->cols);
  const auto step = static_cast<py::ssize_t>(owner->step[0]);
  const auto channels = static_cast<py::ssize_t>(owner->channels());
  if (channels == 1)
    return py::array(py::dtype::of<std::uint8_t>(), {rows, cols}, {step, py::ssize_t{1}},
                     owner->data, base);
  return py::array(py::dtype::of<std::uint8_t>(), {rows, cols, channels},
                   {step, channels, py::ssize_t{1}}, owner->data, base);
}

py::array array_from_image(const Image& image) {
  return array_from_mat(image.has_alpha() ? to_bgra(image.bgr, image.alpha) : image.bgr.clone());
}

std::string config_json(const py::handle& config) {
  if (config.is_none()) return "{}";
  if (!PyDict_Check(config.ptr())) {
    throw Error(ErrorCode::usage,
                "config: must be a dict of --save-config's keys, got a " + type_name(config));
  }
  return config_object(config, "", 0).dump();
}

py::object from_json(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

}  // namespace charanim::python
