#include "charanim/io/gif_writer.hpp"

#include <gif_lib.h>
#include <libimagequant.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <future>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {
namespace {

// libimagequant's speed, 1 (best) – 10 (fastest): its default, the balance its authors chose.
constexpr int kQuantizeSpeed = 4;

}  // namespace

// One frame on its way to the file: the rectangle to write, remapped on a thread of its own
// (frames are remapped in parallel, written in order).
struct FrameJob {
  cv::Rect box;
  std::vector<std::uint8_t> rect;     // the changed rectangle, RGBA, contiguous
  cv::Mat unchanged;                  // CV_8U over the rectangle, 255: keeps the previous colour
  std::vector<std::uint8_t> indices;  // the rectangle, palette indices
  std::vector<GifColorType> colours;  // a local colour table (per-frame palettes), else empty
  int transparent_index = 0;
  bool any_transparent = false;
};

// Frames in flight: one is remapped while the next is rendered and prepared.
constexpr int kSlots = 2;

struct GifWriter::State {
  GifFileType* gif = nullptr;
  liq_attr* attr = nullptr;
  liq_attr* slot_attr[kSlots] = {nullptr, nullptr};       // a copy of attr per slot
  liq_histogram* histogram[kSlots] = {nullptr, nullptr};  // global palette: samples so far
  // Global palette: the quantisation every frame remaps to, one identical copy per slot (a
  // remap writes into its liq_result, so two frames at once need two; a histogram is quantised
  // once, so each copy has its own, of the same samples).
  liq_result* global[kSlots] = {nullptr, nullptr};
  int global_count = 0;                // colours in the global palette (transparent index = this)
  bool started = false;
  cv::Mat previous;                    // previous frame, RGBA (source colours)
  cv::Mat rgba;                        // current frame, RGBA
  FrameJob jobs[kSlots];
  std::future<void> remapping[kSlots];
  int next = 0;  // the slot of the next frame
  ~State() {
    for (std::future<void>& f : remapping)
      if (f.valid()) f.wait();
    if (gif) EGifCloseFile(gif, nullptr);
    for (liq_result* g : global)
      if (g) liq_result_destroy(g);
    for (liq_histogram* h : histogram)
      if (h) liq_histogram_destroy(h);
    for (liq_attr* a : slot_attr)
      if (a) liq_attr_destroy(a);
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

bool same_palette(const liq_palette& a, const liq_palette& b) {
  return a.count == b.count && std::memcmp(a.entries, b.entries, a.count * sizeof(liq_color)) == 0;
}

// Adds an RGBA picture to `histogram` (created on first use).
bool add_sample(liq_histogram*& histogram, liq_attr* attr, const cv::Mat& rgba) {
  if (!histogram) histogram = liq_histogram_create(attr);
  if (!histogram) return false;
  liq_image* image = liq_image_create_rgba(attr, rgba.data, rgba.cols, rgba.rows, 0);
  if (!image) return false;
  const liq_error e = liq_histogram_add_image(histogram, attr, image);
  liq_image_destroy(image);
  return e == LIQ_OK;
}

bool quantize(liq_histogram* histogram, liq_attr* attr, double dithering, liq_result*& result) {
  if (liq_histogram_quantize(histogram, attr, &result) != LIQ_OK) return false;
  liq_set_dithering_level(result, static_cast<float>(dithering));
  return true;
}

// The frame's rectangle to write (the pixels whose colour changed since `previous`, or the
// whole frame) and which of its pixels keep the previous frame's colour; `rgba` is the frame.
void prepare_frame(const cv::Mat& bgra, bool transparent, const cv::Mat& previous, cv::Mat& rgba,
                   FrameJob& job) {
  to_gif_rgba(bgra, rgba, transparent);
  const bool differencing = !transparent && !previous.empty();
  job.box = cv::Rect(0, 0, rgba.cols, rgba.rows);
  job.unchanged.release();
  if (differencing) {
    cv::Mat diff;
    cv::absdiff(rgba, previous, diff);
    cv::Mat changed;
    cv::transform(diff, changed, cv::Matx14f(1, 1, 1, 0));
    changed = changed.reshape(1) > 0;
    job.box = cv::boundingRect(changed);
    if (job.box.area() == 0)
      job.box = cv::Rect(0, 0, 1, 1);  // nothing changed: one transparent pixel
    job.unchanged = changed(job.box) == 0;
  }
  const int w = job.box.width, h = job.box.height;
  job.rect.resize(4 * static_cast<std::size_t>(w) * h);
  job.indices.resize(static_cast<std::size_t>(w) * h);
  cv::Mat rect(h, w, CV_8UC4, job.rect.data());
  rgba(job.box).copyTo(rect);
}

[[noreturn]] void fail_frame(const std::string& target, const std::string& what) {
  throw Error(ErrorCode::input, "cannot write '" + target + "': " + what);
}

// The rectangle's palette indices: remapped to `global`, or to a palette of its own without
// one; unchanged and transparent pixels become the transparent index. Runs on a thread of its
// own: it touches only `job` and `global` (which no other frame uses meanwhile).
void remap_frame(FrameJob& job, liq_attr* attr, liq_result* global, double dithering,
                 const std::string& target) {
  const int w = job.box.width, h = job.box.height;
  liq_image* image = liq_image_create_rgba(attr, job.rect.data(), w, h, 0);
  if (!image) fail_frame(target, "libimagequant could not take the frame");
  liq_result* local = nullptr;
  liq_result* result = global;
  if (!result) {
    if (liq_image_quantize(image, attr, &local) != LIQ_OK) {
      liq_image_destroy(image);
      fail_frame(target, "libimagequant could not quantize the frame");
    }
    liq_set_dithering_level(local, static_cast<float>(dithering));
    result = local;
  }
  const liq_error remap =
      liq_write_remapped_image(result, image, job.indices.data(), job.indices.size());
  const liq_palette* palette = liq_get_palette(result);
  job.transparent_index = static_cast<int>(palette->count);
  job.colours.clear();
  if (local) job.colours = colour_table(palette);
  if (local) liq_result_destroy(local);
  liq_image_destroy(image);
  if (remap != LIQ_OK) fail_frame(target, "libimagequant could not remap the frame");

  job.any_transparent = false;
  for (int y = 0; y < h; ++y) {
    std::uint8_t* idx = &job.indices[static_cast<std::size_t>(y) * w];
    const std::uint8_t* px = &job.rect[4 * static_cast<std::size_t>(y) * w];
    const std::uint8_t* keep = job.unchanged.empty() ? nullptr : job.unchanged.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      if ((keep && keep[x]) || px[4 * x + 3] == 0) {
        idx[x] = static_cast<std::uint8_t>(job.transparent_index);
        job.any_transparent = true;
      }
    }
  }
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
  for (liq_attr*& a : state_->slot_attr) {
    a = liq_attr_copy(state_->attr);
    if (!a) fail(file_, "out of memory");
  }
}

GifWriter::~GifWriter() = default;

void GifWriter::add_palette_sample(const cv::Mat& bgra) {
  CHARANIM_ASSERT(bgra.type() == CV_8UC4 && bgra.size() == spec_.size && !state_->started);
  if (options_.palette != GifPalette::global) return;
  cv::Mat rgba;
  to_gif_rgba(bgra, rgba, spec_.transparent);
  State& s = *state_;
  std::future<bool> second = std::async(std::launch::async, add_sample, std::ref(s.histogram[1]),
                                        s.slot_attr[1], std::cref(rgba));
  const bool first = add_sample(s.histogram[0], s.slot_attr[0], rgba);
  if (!second.get() || !first) fail(file_, "libimagequant could not take a palette sample");
}

void GifWriter::start() {
  GifFileType* gif = state_->gif;
  ColorMapObject* screen_map = nullptr;
  if (options_.palette == GifPalette::global) {
    State& s = *state_;
    CHARANIM_ASSERT(s.histogram[0] != nullptr && s.histogram[1] != nullptr);
    std::future<bool> second =
        std::async(std::launch::async, quantize, s.histogram[1], s.slot_attr[1], options_.dithering,
                   std::ref(s.global[1]));
    const bool first = quantize(s.histogram[0], s.slot_attr[0], options_.dithering, s.global[0]);
    if (!second.get() || !first) fail(file_, "libimagequant could not build the palette");
    const liq_palette* palette = liq_get_palette(state_->global[0]);
    CHARANIM_ASSERT(same_palette(*palette, *liq_get_palette(state_->global[1])));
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
    if (options_.palette == GifPalette::global && !s.histogram[0]) add_palette_sample(bgra);
    start();
  }
  const int slot = s.next;
  FrameJob& job = s.jobs[slot];
  prepare_frame(bgra, spec_.transparent, s.previous, s.rgba, job);
  if (!spec_.transparent) std::swap(s.previous, s.rgba);
  s.remapping[slot] = std::async(std::launch::async, remap_frame, std::ref(job), s.slot_attr[slot],
                                 s.global[slot], options_.dithering, file_.target().string());
  s.next = (slot + 1) % kSlots;
  write_frame(s.next);  // the oldest frame in flight, if any
}

void GifWriter::write_frame(int slot) {
  State& s = *state_;
  if (!s.remapping[slot].valid()) return;
  s.remapping[slot].get();
  const FrameJob& job = s.jobs[slot];
  const int w = job.box.width, h = job.box.height;

  // Frame delay in centiseconds; rounding is carried over so the mean rate matches fps exactly.
  elapsed_cs_ += 100.0 / spec_.fps;
  const int delay = std::max(1, static_cast<int>(std::lround(elapsed_cs_)) - written_cs_);
  written_cs_ += delay;
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = spec_.transparent ? DISPOSE_BACKGROUND : DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay;
  gcb.TransparentColor = job.any_transparent ? job.transparent_index : NO_TRANSPARENT_COLOR;
  GifByteType extension[4];
  EGifGCBToExtension(&gcb, extension);

  ColorMapObject* map = nullptr;
  if (!job.colours.empty()) {
    map = GifMakeMapObject(static_cast<int>(job.colours.size()), job.colours.data());
    if (!map) fail(file_, "out of memory");
  }
  GifFileType* gif = s.gif;
  const bool ok = EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, extension) != GIF_ERROR &&
                  EGifPutImageDesc(gif, job.box.x, job.box.y, w, h, false, map) != GIF_ERROR;
  if (map) GifFreeMapObject(map);
  if (!ok) fail(file_, gif_error(gif->Error));
  for (int y = 0; y < h; ++y) {
    GifPixelType* line = const_cast<GifPixelType*>(&job.indices[static_cast<std::size_t>(y) * w]);
    if (EGifPutLine(gif, line, w) == GIF_ERROR) fail(file_, gif_error(gif->Error));
  }
  ++frames_;
}

void GifWriter::finish() {
  CHARANIM_ASSERT(state_->gif != nullptr);
  for (int k = 0; k < kSlots; ++k) {  // the frames still in flight, oldest first
    write_frame(state_->next);
    state_->next = (state_->next + 1) % kSlots;
  }
  if (frames_ == 0) fail(file_, "no frames to write");
  int err = 0;
  GifFileType* gif = state_->gif;
  state_->gif = nullptr;
  if (EGifCloseFile(gif, &err) == GIF_ERROR) fail(file_, gif_error(err));
  file_.commit();
}

}  // namespace charanim
