#include "charanim/pipeline/animate_image.hpp"

#include <memory>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "animate_prepared.hpp"
#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/atomic_file.hpp"
#include "charanim/pipeline/prepare.hpp"
#include "charanim/render/background.hpp"

namespace charanim {
namespace fs = std::filesystem;

namespace {

// The picture's name in messages, where a file would be named.
constexpr const char* kPictureName = "image";

// Hands the frames to a sink in the form PngFramesWriter writes them: BGR unless transparent.
class SinkWriter final : public AnimationWriter {
 public:
  SinkWriter(const AnimationSpec& spec, const FrameSink& sink) : spec_(spec), sink_(sink) {}

  void push(const cv::Mat& bgra) override {
    CHARANIM_ASSERT(bgra.type() == CV_8UC4 && bgra.size() == spec_.size);
    cv::Mat frame;
    if (spec_.transparent) {
      frame = bgra.clone();
    } else {
      cv::cvtColor(bgra, frame, cv::COLOR_BGRA2BGR);
    }
    sink_(frame);
  }
  void finish() override {}
  std::vector<fs::path> outputs() const override { return {}; }

 private:
  AnimationSpec spec_;
  const FrameSink& sink_;
};

// The bytes of every frame the sink keeps (four channels wherever alpha may be kept).
std::int64_t kept_frame_bytes(const Image& image, const AnimateOptions& options) {
  const bool alpha =
      image.has_alpha() || parse_plate(options.background.plate).kind == PlateKind::transparent;
  return std::int64_t{options.schedule.frames} * image.width() * image.height() * (alpha ? 4 : 3);
}

std::string megapixels(std::int64_t pixels) {
  std::ostringstream s;
  s.precision(3);
  s << static_cast<double>(pixels) / 1e6 << " MP";
  return s.str();
}

}  // namespace

void check_image(const Image& image, const ReadOptions& read) {
  ensure_valid(read);
  const std::string what = std::string("cannot use the ") + kPictureName + ": ";
  if (image.bgr.empty()) throw Error(ErrorCode::input, what + "it has no pixels");
  if (image.bgr.type() != CV_8UC3 || (image.has_alpha() && (image.alpha.type() != CV_8UC1 ||
                                                            image.alpha.size() != image.size()))) {
    throw Error(ErrorCode::input, what + "it is not 8-bit BGR with an alpha of its size");
  }
  const std::int64_t pixels = std::int64_t{image.width()} * image.height();
  if (pixels > read.max_pixels) {
    throw Error(ErrorCode::input, what + std::to_string(image.width()) + "x" +
                                      std::to_string(image.height()) + " pixels (" +
                                      megapixels(pixels) + ") is over the limit of " +
                                      megapixels(read.max_pixels) + " (read.max_pixels)");
  }
}

AnimateReport animate_image(const Image& image, const FrameSink& sink,
                            const AnimateOptions& options, Progress& progress) {
  ensure_valid(options);
  check_image(image, options.read);
  const WriterFactory writer = [&sink](const AnimationSpec& spec) {
    return std::make_unique<SinkWriter>(spec, sink);
  };
  AnimateReport report = animate_prepared("", {}, writer, options, progress, [&](AnimateReport& r) {
    check_memory_budget(kPictureName, {}, image.size(), options, kept_frame_bytes(image, options));
    return prepare_poses(image, {}, options, progress, r);
  });
  report.output_format = "frames";
  return report;
}

AnimateReport animate_image(const Image& image, const fs::path& output,
                            const AnimateOptions& options, Progress& progress) {
  ensure_valid(options);
  check_image(image, options.read);
  // A folder that is missing or not writable is said now, not after the work.
  if (options.format != OutputFormat::null) AtomicFile probe(output);
  return animate_prepared("", output, {}, options, progress, [&](AnimateReport& r) {
    check_memory_budget(kPictureName, output, image.size(), options);
    return prepare_poses(image, output, options, progress, r);
  });
}

}  // namespace charanim
