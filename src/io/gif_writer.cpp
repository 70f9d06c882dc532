#include "charanim/io/gif_writer.hpp"

#include <gif_lib.h>
#include <libimagequant.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {
namespace {

// libimagequant's speed, 1 (best) – 10 (fastest): its default, the balance its authors chose.
constexpr int kQuantizeSpeed = 4;

}  // namespace

struct GifWriter::State {
  GifFileType* gif = nullptr;
  liq_attr* attr = nullptr;
  liq_histogram* histogram = nullptr;  // global palette: samples so far
  liq_result* global = nullptr;        // global palette: the quantisation every frame remaps to
  int global_count = 0;                // colours in the global palette (transparent index = this)
  bool started = false;
  cv::Mat previous;                    // previous frame, RGBA (source colours)
  cv::Mat rgba;                        // current frame, RGBA
  std::vector<std::uint8_t> rect;      // the changed rectangle, RGBA, contiguous
  std::vector<std::uint8_t> indices;   // the changed rectangle, palette indices
  ~State() {
    if (gif) EGifCloseFile(gif, nullptr);
    if (global) liq_result_destroy(global);
    if (histogram) liq_histogram_destroy(histogram);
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

// RGBA with binary alpha for transparent animations (< 128 → fully transparent black), or
// opaque.
void to_gif_rgba(const cv::Mat& bgra, cv::Mat& rgba, bool transparent) {
  cv::cvtColor(bgra, rgba, cv::COLOR_BGRA2RGBA);
  if (transparent) {
    rgba.forEach<cv::Vec4b>([](cv::Vec4b& p, const int*) {
      if (p[3] < 128) {
        p = cv::Vec4b(0, 0, 0, 0);
      } else {
        p[3] = 255;
      }
    });
  } else {
    rgba.forEach<cv::Vec4b>([](cv::Vec4b& p, const int*) { p[3] = 255; });
  }
}

// A colour table of `count` palette entries plus the transparent entry at index `count`,
// padded to a power of two as GIF requires.
std::vector<GifColorType> colour_table(const liq_palette* palette) {
  int table = 2;
  while (table < static_cast<int>(palette->count) + 1) table *= 2;
  std::vector<GifColorType> colours(static_cast<std::size_t>(table), GifColorType{0, 0, 0});
  for (unsigned i = 0; i < palette->count; ++i) {
    colours[i] = GifColorType{palette->entries[i].r, palette->entries[i].g, palette->entries[i].b};
  }
  return colours;
}

}  // namespace

GifWriter::GifWriter(const std::filesystem::path& path, const AnimationSpec& spec,
                     const GifOptions& options, int quality)
    : spec_(spec), options_(options), file_(path), state_(std::make_unique<State>()) {
  ensure_valid(options_);
  if (spec_.size.width > 65535 || spec_.size.height > 65535) {
    fail(file_, "GIF frames are limited to 65535 pixels a side");
  }
  int err = 0;
  state_->gif = EGifOpenFileName(file_.temp_path().c_str(), false, &err);
  if (!state_->gif) fail(file_, gif_error(err));
  EGifSetGifVersion(state_->gif, true);
  state_->attr = liq_attr_create();
  liq_set_speed(state_->attr, kQuantizeSpeed);
  liq_set_quality(state_->attr, 0, quality < 0 ? 90 : quality);
  liq_set_max_colors(state_->attr, 255);  // index 255 (or the first free one) is transparent
}

GifWriter::~GifWriter() = default;

void GifWriter::add_palette_sample(const cv::Mat& bgra) {
  CHARANIM_ASSERT(bgra.type() == CV_8UC4 && bgra.size() == spec_.size && !state_->started);
  if (options_.palette != GifPalette::global) return;
  if (!state_->histogram) state_->histogram = liq_histogram_create(state_->attr);
  cv::Mat rgba;
  to_gif_rgba(bgra, rgba, spec_.transparent);
  liq_image* image =
      liq_image_create_rgba(state_->attr, rgba.data, rgba.cols, rgba.rows, 0);
  if (!image) fail(file_, "libimagequant could not take a palette sample");
  const liq_error e = liq_histogram_add_image(state_->histogram, state_->attr, image);
  liq_image_destroy(image);
  if (e != LIQ_OK) fail(file_, "libimagequant could not take a palette sample");
}

void GifWriter::start() {
  GifFileType* gif = state_->gif;
  ColorMapObject* screen_map = nullptr;
  if (options_.palette == GifPalette::global) {
    CHARANIM_ASSERT(state_->histogram != nullptr);
    if (liq_histogram_quantize(state_->histogram, state_->attr, &state_->global) != LIQ_OK) {
      fail(file_, "libimagequant could not build the palette");
    }
    liq_set_dithering_level(state_->global, static_cast<float>(options_.dithering));
    const liq_palette* palette = liq_get_palette(state_->global);
    state_->global_count = static_cast<int>(palette->count);
    std::vector<GifColorType> colours = colour_table(palette);
    screen_map = GifMakeMapObject(static_cast<int>(colours.size()), colours.data());
    if (!screen_map) fail(file_, "out of memory");
  }
  const bool ok =
      EGifPutScreenDesc(gif, spec_.size.width, spec_.size.height, 8, 0, screen_map) != GIF_ERROR;
  if (screen_map) GifFreeMapObject(screen_map);
  if (!ok) fail(file_, gif_error(gif->Error));
  // NETSCAPE2.0 application extension: repeat count (0 = forever). Without it a GIF plays once.
  if (spec_.loop_count != 1) {
    const int repeats = spec_.loop_count == 0 ? 0 : spec_.loop_count - 1;
    const std::uint8_t app[] = {'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0'};
    const std::uint8_t loop[] = {1, static_cast<std::uint8_t>(repeats & 0xFF),
                                 static_cast<std::uint8_t>((repeats >> 8) & 0xFF)};
    if (EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
        EGifPutExtensionBlock(gif, 11, app) == GIF_ERROR ||
        EGifPutExtensionBlock(gif, 3, loop) == GIF_ERROR ||
        EGifPutExtensionTrailer(gif) == GIF_ERROR) {
      fail(file_, gif_error(gif->Error));
    }
  }
  state_->started = true;
}

void GifWriter::push(const cv::Mat& bgra) {
  CHARANIM_ASSERT(bgra.type() == CV_8UC4 && bgra.size() == spec_.size);
  CHARANIM_ASSERT(state_->gif != nullptr);
  State& s = *state_;
  if (!s.started) {
    if (options_.palette == GifPalette::global && !s.histogram) add_palette_sample(bgra);
    start();
  }
  to_gif_rgba(bgra, s.rgba, spec_.transparent);

  // The rectangle to write and which of its pixels keep the previous frame's colour.
  const bool differencing = !spec_.transparent && !s.previous.empty();
  cv::Rect box(0, 0, spec_.size.width, spec_.size.height);
  cv::Mat unchanged;  // CV_8U over the whole frame, 255 where the colour did not change
  if (differencing) {
    cv::Mat diff;
    cv::absdiff(s.rgba, s.previous, diff);
    cv::Mat changed;
    cv::transform(diff, changed, cv::Matx14f(1, 1, 1, 0));
    changed = changed.reshape(1) > 0;
    unchanged = changed == 0;
    box = cv::boundingRect(changed);
    if (box.area() == 0) box = cv::Rect(0, 0, 1, 1);  // nothing changed: one transparent pixel
  }
  const int w = box.width, h = box.height;
  s.rect.resize(4 * static_cast<std::size_t>(w) * h);
  s.indices.resize(static_cast<std::size_t>(w) * h);
  cv::Mat rect(h, w, CV_8UC4, s.rect.data());
  s.rgba(box).copyTo(rect);

  liq_image* image = liq_image_create_rgba(s.attr, s.rect.data(), w, h, 0);
  if (!image) fail(file_, "libimagequant could not take the frame");
  liq_result* local = nullptr;
  liq_result* result = s.global;
  if (!result) {
    if (liq_image_quantize(image, s.attr, &local) != LIQ_OK) {
      liq_image_destroy(image);
      fail(file_, "libimagequant could not quantize the frame");
    }
    liq_set_dithering_level(local, static_cast<float>(options_.dithering));
    result = local;
  }
  const liq_error remap = liq_write_remapped_image(result, image, s.indices.data(), s.indices.size());
  const liq_palette* palette = liq_get_palette(result);
  const int transparent_index = static_cast<int>(palette->count);
  std::vector<GifColorType> colours;
  if (local) colours = colour_table(palette);
  if (local) liq_result_destroy(local);
  liq_image_destroy(image);
  if (remap != LIQ_OK) fail(file_, "libimagequant could not remap the frame");

  bool any_transparent = false;
  for (int y = 0; y < h; ++y) {
    std::uint8_t* idx = &s.indices[static_cast<std::size_t>(y) * w];
    const cv::Vec4b* px = rect.ptr<cv::Vec4b>(y);
    const std::uint8_t* keep = differencing ? unchanged.ptr<std::uint8_t>(box.y + y) + box.x : nullptr;
    for (int x = 0; x < w; ++x) {
      if ((keep && keep[x]) || px[x][3] == 0) {
        idx[x] = static_cast<std::uint8_t>(transparent_index);
        any_transparent = true;
      }
    }
  }

  // Frame delay in centiseconds; rounding is carried over so the mean rate matches fps exactly.
  elapsed_cs_ += 100.0 / spec_.fps;
  const int delay = std::max(1, static_cast<int>(std::lround(elapsed_cs_)) - written_cs_);
  written_cs_ += delay;
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = spec_.transparent ? DISPOSE_BACKGROUND : DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay;
  gcb.TransparentColor = any_transparent ? transparent_index : NO_TRANSPARENT_COLOR;
  GifByteType extension[4];
  EGifGCBToExtension(&gcb, extension);

  ColorMapObject* map = nullptr;
  if (!colours.empty()) {
    map = GifMakeMapObject(static_cast<int>(colours.size()), colours.data());
    if (!map) fail(file_, "out of memory");
  }
  GifFileType* gif = s.gif;
  const bool ok = EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, extension) != GIF_ERROR &&
                  EGifPutImageDesc(gif, box.x, box.y, w, h, false, map) != GIF_ERROR;
  if (map) GifFreeMapObject(map);
  if (!ok) fail(file_, gif_error(gif->Error));
  for (int y = 0; y < h; ++y) {
    if (EGifPutLine(gif, &s.indices[static_cast<std::size_t>(y) * w], w) == GIF_ERROR) {
      fail(file_, gif_error(gif->Error));
    }
  }
  if (!spec_.transparent) std::swap(s.previous, s.rgba);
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
