#include "charanim/io/sprite_sheet_writer.hpp"

#include <png.h>

#include <cmath>
#include <csetjmp>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

namespace charanim {
namespace fs = std::filesystem;

struct SpriteSheetWriter::Png {
  std::FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~Png() {
    if (png) png_destroy_write_struct(&png, info ? &info : nullptr);
    if (file) std::fclose(file);
  }
};

namespace {

// libpng reports errors by longjmp; these wrappers keep every libpng call behind a setjmp with
// no C++ objects in between, and return false on failure.
bool png_start(png_structp png, png_infop info, std::FILE* file, int width, int height, bool rgba) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               rgba ? PNG_COLOR_TYPE_RGB_ALPHA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 6);
  png_write_info(png, info);
  png_set_bgr(png);
  return true;
}

bool png_rows(png_structp png, const cv::Mat& strip) {
  if (setjmp(png_jmpbuf(png))) return false;
  for (int y = 0; y < strip.rows; ++y) png_write_row(png, strip.ptr<png_byte>(y));
  return true;
}

bool png_end(png_structp png, png_infop info) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_write_end(png, info);
  return true;
}

}  // namespace

SpriteSheetLayout sprite_sheet_layout(int frames, cv::Size frame) {
  CHARANIM_ASSERT(frames > 0);
  SpriteSheetLayout l;
  l.columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(frames))));
  l.rows = (frames + l.columns - 1) / l.columns;
  l.sheet = cv::Size(l.columns * frame.width, l.rows * frame.height);
  return l;
}

fs::path sprite_sheet_json_path(const fs::path& sheet) {
  fs::path p = sheet;
  p.replace_extension(".json");
  return p;
}

SpriteSheetWriter::SpriteSheetWriter(const fs::path& path, const AnimationSpec& spec)
    : spec_(spec), file_(path), json_(sprite_sheet_json_path(path)), png_(std::make_unique<Png>()) {
  if (spec_.frames <= 0) {
    throw Error(ErrorCode::internal, "internal error: the sprite sheet needs the frame count up front");
  }
  layout_ = sprite_sheet_layout(spec_.frames, spec_.size);
  if (layout_.sheet.width > 1 << 20 || layout_.sheet.height > 1 << 20) {
    throw Error(ErrorCode::usage, "sprite sheet '" + path.string() + "' would be " +
                                      std::to_string(layout_.sheet.width) + "×" +
                                      std::to_string(layout_.sheet.height) + " pixels: use fewer frames");
  }
  png_->file = std::fopen(file_.temp_path().c_str(), "wb");
  png_->png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png_->png) png_->info = png_create_info_struct(png_->png);
  if (!png_->file || !png_->info ||
      !png_start(png_->png, png_->info, png_->file, layout_.sheet.width, layout_.sheet.height,
                 spec_.transparent)) {
    throw Error(ErrorCode::input, "cannot write '" + path.string() + "'");
  }
  strip_ = cv::Mat(spec_.size.height, layout_.sheet.width, spec_.transparent ? CV_8UC4 : CV_8UC3,
                   cv::Scalar::all(0));
}

SpriteSheetWriter::~SpriteSheetWriter() = default;

void SpriteSheetWriter::flush_strip() {
  if (!png_rows(png_->png, strip_)) {
    throw Error(ErrorCode::input, "cannot write '" + file_.target().string() + "'");
  }
  strip_.setTo(cv::Scalar::all(0));
  ++strips_written_;
}

void SpriteSheetWriter::push(const cv::Mat& bgra) {
  CHARANIM_ASSERT(bgra.type() == CV_8UC4 && bgra.size() == spec_.size);
  CHARANIM_ASSERT(frames_ < spec_.frames);
  const int column = frames_ % layout_.columns;
  cv::Mat cell = strip_(cv::Rect(column * spec_.size.width, 0, spec_.size.width, spec_.size.height));
  if (spec_.transparent) {
    bgra.copyTo(cell);
  } else {
    cv::cvtColor(bgra, cell, cv::COLOR_BGRA2BGR);
  }
  ++frames_;
  if (column == layout_.columns - 1) flush_strip();
}

void SpriteSheetWriter::finish() {
  if (frames_ % layout_.columns != 0) flush_strip();
  while (strips_written_ < layout_.rows) flush_strip();  // fewer frames than announced
  if (!png_end(png_->png, png_->info) || std::fclose(png_->file) != 0) {
    png_->file = nullptr;
    throw Error(ErrorCode::input, "cannot write '" + file_.target().string() + "'");
  }
  png_->file = nullptr;

  nlohmann::ordered_json j;
  j["image"] = file_.target().filename().string();
  j["size"] = {{"w", layout_.sheet.width}, {"h", layout_.sheet.height}};
  j["frame_size"] = {{"w", spec_.size.width}, {"h", spec_.size.height}};
  j["columns"] = layout_.columns;
  j["rows"] = layout_.rows;
  j["fps"] = spec_.fps;
  j["loop_count"] = spec_.loop_count;
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  double elapsed = 0;
  long long written = 0;
  for (int i = 0; i < frames_; ++i) {
    elapsed += 1000.0 / spec_.fps;
    const long long duration = std::llround(elapsed) - written;
    written += duration;
    frames.push_back({{"x", (i % layout_.columns) * spec_.size.width},
                      {"y", (i / layout_.columns) * spec_.size.height},
                      {"w", spec_.size.width},
                      {"h", spec_.size.height},
                      {"duration_ms", duration}});
  }
  j["frames"] = std::move(frames);
  {
    std::ofstream out(json_.temp_path(), std::ios::binary | std::ios::trunc);
    out << j.dump(2) << "\n";
    if (!out) throw Error(ErrorCode::input, "cannot write '" + json_.target().string() + "'");
  }
  file_.commit();
  json_.commit();
}

std::vector<fs::path> SpriteSheetWriter::outputs() const { return {file_.target(), json_.target()}; }

}  // namespace charanim
