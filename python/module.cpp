// The Python module `charanim`: extract, faces and animate on numpy arrays, with the CLI's
// options (config dicts in the format of --save-config), results and errors. The library works
// with the GIL released.

#include <atomic>
#include <exception>
#include <filesystem>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/image_io.hpp"
#include "charanim/pipeline/animate_image.hpp"
#include "charanim/pipeline/config.hpp"
#include "charanim/pipeline/extract_report.hpp"
#include "charanim/pipeline/face_reader.hpp"
#include "charanim/version.hpp"
#include "convert.hpp"

namespace charanim::python {
namespace {

namespace fs = std::filesystem;

// ---- Errors: one class per exit code of the CLI -------------------------------------------------

struct ErrorClasses {
  PyObject* base = nullptr;     // charanim.Error: internal errors (exit code 1) and the base
  PyObject* usage = nullptr;    // charanim.UsageError (2)
  PyObject* input = nullptr;    // charanim.InputError (3)
  PyObject* nothing = nullptr;  // charanim.NoCharacterError (4)
};
ErrorClasses errors;  // the module's own references: it is loaded once per process

PyObject* add_error_class(py::module_& m, const char* name, PyObject* base, ErrorCode code,
                          const char* doc) {
  PyObject* cls =
      PyErr_NewExceptionWithDoc((std::string("charanim.") + name).c_str(), doc, base, nullptr);
  if (!cls) throw py::error_already_set();
  py::handle(cls).attr("exit_code") = static_cast<int>(code);
  m.add_object(name, py::handle(cls));
  return cls;
}

PyObject* error_class(ErrorCode code) {
  switch (code) {
    case ErrorCode::usage:
      return errors.usage;
    case ErrorCode::input:
      return errors.input;
    case ErrorCode::nothing_to_animate:
      return errors.nothing;
    default:
      return errors.base;
  }
}

void register_errors(py::module_& m) {
  errors.base = add_error_class(m, "Error", PyExc_Exception, ErrorCode::internal,
                                "An error of charanim; exit_code is the CLI's exit status for it "
                                "(1 for an internal error).");
  errors.usage = add_error_class(m, "UsageError", errors.base, ErrorCode::usage,
                                 "A bad option or value (the CLI's exit code 2).");
  errors.input = add_error_class(m, "InputError", errors.base, ErrorCode::input,
                                 "An unusable picture or file (the CLI's exit code 3).");
  errors.nothing =
      add_error_class(m, "NoCharacterError", errors.base, ErrorCode::nothing_to_animate,
                      "No character found, nothing moves (the CLI's exit code 4).");
  // As the CLI's main() maps them; Python's own errors and MemoryError are left to pybind11.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const py::error_already_set&) {
      throw;
    } catch (const py::builtin_exception&) {
      throw;
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const Error& e) {
      PyErr_SetString(error_class(e.code()), e.what());
    } catch (const cv::Exception& e) {
      PyErr_SetString(errors.base, (std::string("internal error (OpenCV): ") + e.what()).c_str());
    } catch (const std::exception& e) {
      PyErr_SetString(errors.base, (std::string("internal error: ") + e.what()).c_str());
    }
  });
}

// ---- Progress: an optional Python callable ------------------------------------------------------

// Calls progress(stage, done, total) with the GIL taken for the call. The first exception it
// raises stops the calls and is raised once the library has returned.
class CallableProgress final : public Progress {
 public:
  explicit CallableProgress(py::object callback) : callback_(std::move(callback)) {}

  void begin_stage(std::string_view name, int total) override {
    stage_ = name;
    total_ = total;
    call(0);
  }
  void step(int done) override { call(done); }
  void end_stage() override {}

  // With the GIL: raises what the callable raised, if it did.
  void raise_if_failed() const {
    if (failed_) std::rethrow_exception(error_);
  }

 private:
  void call(int done) {
    if (!callback_ || failed_) return;
    py::gil_scoped_acquire gil;
    try {
      callback_(stage_, done, total_);
    } catch (...) {
      error_ = std::current_exception();
      failed_ = true;
    }
  }

  py::object callback_;  // null: no calls
  std::string stage_;
  int total_ = 0;
  std::atomic<bool> failed_{false};
  std::exception_ptr error_;
};

// ---- Calls --------------------------------------------------------------------------------------

// OpenCV 4.6 builds its BGR → Lab tables on first use without a lock (color_lab.cpp,
// initLabTabs): calls from several Python threads would each build them. Built once, first.
void build_lab_tables() {
  static std::once_flag once;
  std::call_once(once, [] {
    cv::Mat lab;
    cv::cvtColor(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(0)), lab, cv::COLOR_BGR2Lab);
  });
}

// The options of a config dict, applied onto the defaults as `--config` applies a file.
AnimateOptions options_from(const py::handle& config) {
  AnimateOptions options;
  apply_config_json(config_json(config), options);
  return options;
}

// Each warning of the library as a Python RuntimeWarning (the CLI says them on stderr).
void warn(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings)
    if (PyErr_WarnEx(PyExc_RuntimeWarning, ("charanim: " + w).c_str(), 2) != 0)
      throw py::error_already_set();
}

py::object default_config() { return from_json(config_to_json(AnimateOptions{})); }

py::array read_picture(const py::handle& path, std::int64_t max_pixels) {
  const fs::path file = py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
  ReadOptions read;
  read.max_pixels = max_pixels;
  Image image;
  {
    py::gil_scoped_release release;
    image = read_image(file, read);
  }
  return array_from_image(image);
}

py::tuple extract(const py::handle& array, const py::handle& config) {
  const AnimateOptions options = options_from(config);
  if (auto problem = first_problem(
          {options.read.validate(), options.extract.validate(), options.face.validate()}))
    throw Error(ErrorCode::usage, *problem);
  const Image image = image_from_array(array);
  check_image(image, options.read);
  FaceReader faces(options.face);  // a face found in the picture guides the extraction
  Matte matte;
  std::string report;
  {
    py::gil_scoped_release release;
    build_lab_tables();
    if (!image.has_alpha() || is_constant(image.alpha, 255)) faces.start();
    matte = extract_character(image, options.extract, faces.boxes_of(image.bgr));
    report = extract_report_json("", image, matte, faces, 0.0);
  }
  if (!faces.problem().empty())
    warn({"no face model (" + faces.problem() + "): the extraction goes without a face"});
  return py::make_tuple(array_from_mat(matte.alpha), from_json(report));
}

py::dict face_dict(const Face& face) {
  py::array_t<double> landmarks({kFaceLandmarks, 2});
  auto points = landmarks.mutable_unchecked<2>();
  for (int k = 0; k < kFaceLandmarks; ++k) {
    points(k, 0) = face.landmarks[static_cast<std::size_t>(k)].x();
    points(k, 1) = face.landmarks[static_cast<std::size_t>(k)].y();
  }
  py::dict d;
  d["score"] = face.score;
  d["box"] = py::make_tuple(face.box.x, face.box.y, face.box.width, face.box.height);
  d["landmarks"] = landmarks;
  d["yaw_estimate"] = face.yaw_estimate;
  return d;
}

py::list faces(const py::handle& array, const py::handle& config) {
  const AnimateOptions options = options_from(config);
  if (auto problem = first_problem({options.read.validate(), options.face.validate()}))
    throw Error(ErrorCode::usage, *problem);
  const Image image = image_from_array(array);
  check_image(image, options.read);
  FaceReader reader(options.face);
  std::vector<Face> found;
  {
    py::gil_scoped_release release;
    reader.start();
    found = reader.read(image.bgr);
  }
  if (!reader.problem().empty()) throw Error(ErrorCode::input, reader.problem());
  py::list out;
  for (const Face& f : found) out.append(face_dict(f));
  return out;
}

py::object animate(const py::handle& array, const py::handle& config, const py::handle& output,
                   const py::handle& progress) {
  const AnimateOptions options = options_from(config);
  ensure_valid(options);
  const Image image = image_from_array(array);
  std::optional<fs::path> file;
  if (!output.is_none())
    file = py::str(py::module_::import("os").attr("fspath")(output)).cast<std::string>();
  CallableProgress calls(progress.is_none() ? py::object()
                                            : py::reinterpret_borrow<py::object>(progress));
  std::vector<cv::Mat> frames;
  AnimateReport report;
  {
    py::gil_scoped_release release;
    build_lab_tables();
    if (file) {
      report = animate_image(image, *file, options, calls);
    } else {
      report = animate_image(
          image, [&frames](const cv::Mat& f) { frames.push_back(f); }, options, calls);
    }
  }
  calls.raise_if_failed();
  warn(report.warnings);
  py::object dict = from_json(to_json(report));
  if (file) return dict;
  py::list list;
  for (cv::Mat& f : frames) list.append(array_from_mat(std::move(f)));
  return py::make_tuple(list, dict);
}

}  // namespace
}  // namespace charanim::python

PYBIND11_MODULE(charanim, m) {
  using namespace charanim;
  using namespace charanim::python;
  m.doc() =
      "charanim: animate the character in a single still picture.\n\n"
      "Pictures are numpy uint8 arrays as OpenCV's Python module uses them: H×W×3 BGR or H×W×4 "
      "BGRA. A config is a dict with the keys of `charanim animate --save-config`'s JSON "
      "(default_config() has them all); keys left out keep their defaults.";
  m.attr("__version__") = kVersion;
  register_errors(m);

  m.def("default_config", &default_config,
        "Every option with its default, as `charanim animate --save-config` writes them.");
  m.def("read_image", &read_picture, py::arg("path"), py::kw_only(),
        py::arg("max_pixels") = ReadOptions{}.max_pixels,
        "Reads a picture as the CLI reads it (upright by its EXIF orientation, converted to sRGB "
        "from its ICC profile, 8 bits): H×W×3 BGR, or H×W×4 BGRA when it has an alpha channel.");
  m.def("extract", &extract, py::arg("image"), py::arg("config") = py::none(),
        "The character's matte: (alpha, report). alpha is H×W uint8, 255 = character; report is "
        "the dict of `charanim extract --report`. Uses the config's \"extract\" and \"face\" "
        "sections.");
  m.def("faces", &faces, py::arg("image"), py::arg("config") = py::none(),
        "The faces dlib reads, best first: a list of {score, box: (x, y, w, h), landmarks: 68×2 "
        "float array of (x, y), yaw_estimate}. Uses the config's \"face\" section.");
  m.def("animate", &animate, py::arg("image"), py::arg("config") = py::none(),
        py::arg("output") = py::none(), py::kw_only(), py::arg("progress") = py::none(),
        "Animates the character: (frames, report), frames a list of arrays equal to the PNG "
        "frames of `charanim animate` (H×W×3 BGR, H×W×4 BGRA when the plate is transparent), "
        "report the dict of --report. With output=\"x.gif\" (any format of the CLI) the file is "
        "written as the CLI writes it and the report is returned. progress(stage, done, total) "
        "is called as the work goes on; an exception it raises stops the calls and is raised "
        "when the work is done.");
}
