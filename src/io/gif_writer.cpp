#include "charanim/io/gif_writer.hpp"

#include <gif_lib.h>
#include <libimagequant.h>

#include <cmath>
#include <cstring>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

struct GifWriter::State {
  GifFileType* gif = nullptr;
  liq_attr* attr = nullptr;
  std::vector<std::uint8_t> rgba;     // one frame, RGBA, reused
  std::vector<std::uint8_t> indices;  // one frame, palette indices, reused
  ~State() {
    if (gif) EGifCloseFile(gif, nullptr);
    if (attr) liq_attr_destroy(attr);
  }
};

namespace {

[[noreturn]] void fail(const AtomicFile& file, const std::string& what) {
  throw Error(ErrorCode::input, "cannot write '" + file.target().string() + "': " + what);
}

std::string gif_error(int code) {
  const char* s = GifErrorString(code);
  return s ? s : "giflib error " + std::to_string(code);
}

}  // namespace

GifWriter::GifWriter(const std::filesystem::path& path, const AnimationSpec& spec,
                     const GifOptions& options)
    : spec_(spec), options_(options), file_(path), state_(std::make_unique<State>()) {
  ensure_valid(options_);
  if (spec_.size.width > 65535 || spec_.size.height > 65535) {
    fail(file_, "GIF frames are limited to 65535 pixels a side");
  }
  int err = 0;
  state_->gif = EGifOpenFileName(file_.temp_path().c_str(), false, &err);
  if (!state_->gif) fail(file_, gif_error(err));
  EGifSetGifVersion(state_->gif, true);
  if (EGifPutScreenDesc(state_->gif, spec_.size.width, spec_.size.height, 8, 0, nullptr) ==
      GIF_ERROR) {
    fail(file_, gif_error(state_->gif->Error));
  }
  // NETSCAPE2.0 application extension: loop count (0 = forever).
  const std::uint8_t app[] = {'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0', '3'};
  const std::uint8_t loop[] = {1, static_cast<std::uint8_t>(spec_.loop_count & 0xFF),
                               static_cast<std::uint8_t>((spec_.loop_count >> 8) & 0xFF)};
  if (EGifPutExtensionLeader(state_->gif, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
      EGifPutExtensionBlock(state_->gif, 11, app) == GIF_ERROR ||
      EGifPutExtensionBlock(state_->gif, 3, loop) == GIF_ERROR ||
      EGifPutExtensionTrailer(state_->gif) == GIF_ERROR) {
    fail(file_, gif_error(state_->gif->Error));
  }
  state_->attr = liq_attr_create();
  liq_set_speed(state_->attr, options_.speed);
  liq_set_quality(state_->attr, 0, options_.quality);
  const std::size_t n = static_cast<std::size_t>(spec_.size.area());
  state_->rgba.resize(4 * n);
  state_->indices.resize(n);
}

GifWriter::~GifWriter() = default;

void GifWriter::push(const cv::Mat& bgra) {
  CHARANIM_ASSERT(bgra.type() == CV_8UC4 && bgra.size() == spec_.size);
  CHARANIM_ASSERT(state_->gif != nullptr);
  const int w = spec_.size.width, h = spec_.size.height;
  cv::Mat rgba(spec_.size, CV_8UC4, state_->rgba.data());
  cv::cvtColor(bgra, rgba, cv::COLOR_BGRA2RGBA);
  if (spec_.transparent) {
    // GIF transparency is binary: coverage below one half is transparent, the rest opaque.
    for (std::size_t i = 0; i < state_->indices.size(); ++i) {
      std::uint8_t* p = &state_->rgba[4 * i];
      if (p[3] < 128) {
        std::memset(p, 0, 4);
      } else {
        p[3] = 255;
      }
    }
  } else {
    rgba.forEach<cv::Vec4b>([](cv::Vec4b& p, const int*) { p[3] = 255; });
  }

  liq_image* image = liq_image_create_rgba(state_->attr, state_->rgba.data(), w, h, 0);
  if (!image) fail(file_, "libimagequant could not take the frame");
  liq_result* result = nullptr;
  if (liq_image_quantize(image, state_->attr, &result) != LIQ_OK) {
    liq_image_destroy(image);
    fail(file_, "libimagequant could not quantize the frame");
  }
  liq_set_dithering_level(result, static_cast<float>(options_.dithering));
  const liq_error remap = liq_write_remapped_image(result, image, state_->indices.data(),
                                                   state_->indices.size());
  const liq_palette* palette = liq_get_palette(result);
  int transparent_index = -1;
  // GIF colour tables have a power-of-two size.
  int table = 2;
  while (table < static_cast<int>(palette->count)) table *= 2;
  std::vector<GifColorType> colours(static_cast<std::size_t>(table), GifColorType{0, 0, 0});
  for (unsigned i = 0; i < palette->count; ++i) {
    colours[i] = GifColorType{palette->entries[i].r, palette->entries[i].g, palette->entries[i].b};
    if (palette->entries[i].a < 128 && transparent_index < 0) transparent_index = static_cast<int>(i);
  }
  liq_result_destroy(result);
  liq_image_destroy(image);
  if (remap != LIQ_OK) fail(file_, "libimagequant could not remap the frame");

  // Frame delay in centiseconds; rounding is carried over so the mean rate matches fps exactly.
  elapsed_cs_ += 100.0 / spec_.fps;
  const int delay = std::max(1, static_cast<int>(std::lround(elapsed_cs_)) - written_cs_);
  written_cs_ += delay;
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = spec_.transparent ? DISPOSE_BACKGROUND : DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay;
  gcb.TransparentColor = transparent_index >= 0 ? transparent_index : NO_TRANSPARENT_COLOR;
  GifByteType extension[4];
  EGifGCBToExtension(&gcb, extension);

  ColorMapObject* map = GifMakeMapObject(table, colours.data());
  if (!map) fail(file_, "out of memory");
  GifFileType* gif = state_->gif;
  const bool ok = EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, extension) != GIF_ERROR &&
                  EGifPutImageDesc(gif, 0, 0, w, h, false, map) != GIF_ERROR;
  GifFreeMapObject(map);
  if (!ok) fail(file_, gif_error(gif->Error));
  for (int y = 0; y < h; ++y) {
    if (EGifPutLine(gif, &state_->indices[static_cast<std::size_t>(y) * w], w) == GIF_ERROR) {
      fail(file_, gif_error(gif->Error));
    }
  }
  ++frames_;
}

void GifWriter::finish() {
  CHARANIM_ASSERT(state_->gif != nullptr);
  if (frames_ == 0) fail(file_, "no frames to write");
  int err = 0;
  GifFileType* gif = state_->gif;
  state_->gif = nullptr;
  if (EGifCloseFile(gif, &err) == GIF_ERROR) fail(file_, gif_error(err));
  file_.commit();
}

}  // namespace charanim
