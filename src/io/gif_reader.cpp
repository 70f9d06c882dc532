// GIF input (GIF89a specification): a single-frame GIF is read with giflib, record by record, so
// that nothing past the first frame is decoded; a second frame means an animation, refused.

#include <gif_lib.h>

#include <cstring>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "readers.hpp"

namespace charanim::detail {
namespace {

struct GifSource {
  std::span<const std::uint8_t> bytes;
  std::size_t pos = 0;
};

int gif_read_bytes(GifFileType* gif, GifByteType* out, int n) {
  auto* source = static_cast<GifSource*>(gif->UserData);
  const std::size_t count = std::min<std::size_t>(static_cast<std::size_t>(std::max(n, 0)),
                                                  source->bytes.size() - source->pos);
  std::memcpy(out, source->bytes.data() + source->pos, count);
  source->pos += count;
  return static_cast<int>(count);
}

struct GifCloser {
  void operator()(GifFileType* gif) const {
    int error = 0;
    DGifCloseFile(gif, &error);
  }
};
using GifFile = std::unique_ptr<GifFileType, GifCloser>;

[[noreturn]] void gif_failed(const std::string& what, int code) {
  const char* reason = GifErrorString(code);
  throw Error(ErrorCode::input, what + "the GIF data is truncated or corrupt (" +
                                    (reason ? reason : "giflib failed") + ")");
}

// The first frame's palette indices, de-interlaced (rows stored in four passes: every 8th from
// 0, every 8th from 4, every 4th from 2, every 2nd from 1).
cv::Mat read_indices(GifFileType* gif, const std::string& what) {
  const GifImageDesc& d = gif->Image;
  cv::Mat indices(d.Height, d.Width, CV_8UC1);
  if (!d.Interlace) {
    for (int y = 0; y < d.Height; ++y)
      if (DGifGetLine(gif, indices.ptr(y), d.Width) != GIF_OK) gif_failed(what, gif->Error);
    return indices;
  }
  static constexpr int kStart[4] = {0, 4, 2, 1}, kStep[4] = {8, 8, 4, 2};
  for (int pass = 0; pass < 4; ++pass)
    for (int y = kStart[pass]; y < d.Height; y += kStep[pass])
      if (DGifGetLine(gif, indices.ptr(y), d.Width) != GIF_OK) gif_failed(what, gif->Error);
  return indices;
}

// Skips an extension's blocks, keeping the transparent index of a graphic control extension.
void read_extension(GifFileType* gif, int& transparent, const std::string& what) {
  int code = 0;
  GifByteType* block = nullptr;
  if (DGifGetExtension(gif, &code, &block) != GIF_OK) gif_failed(what, gif->Error);
  if (code == GRAPHICS_EXT_FUNC_CODE && block && block[0] >= 4) {
    GraphicsControlBlock gcb;
    if (DGifExtensionToGCB(block[0], block + 1, &gcb) == GIF_OK) transparent = gcb.TransparentColor;
  }
  while (block) {
    if (DGifGetExtensionNext(gif, &block) != GIF_OK) gif_failed(what, gif->Error);
  }
}

// The frame on the logical screen: palette colours, transparent where the frame says so or does
// not reach (an index beyond the palette is black, as giflib's own tools draw it).
cv::Mat compose(const GifFileType* gif, const ColorMapObject* map, const cv::Mat& indices,
                int transparent) {
  const GifImageDesc& d = gif->Image;
  cv::Mat bgra(gif->SHeight, gif->SWidth, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  const cv::Rect frame =
      cv::Rect(d.Left, d.Top, d.Width, d.Height) & cv::Rect(0, 0, bgra.cols, bgra.rows);
  for (int y = frame.y; y < frame.y + frame.height; ++y) {
    const std::uint8_t* in = indices.ptr(y - d.Top);
    cv::Vec4b* out = bgra.ptr<cv::Vec4b>(y);
    for (int x = frame.x; x < frame.x + frame.width; ++x) {
      const int i = in[x - d.Left];
      if (i == transparent) continue;
      const GifColorType c = i < map->ColorCount ? map->Colors[i] : GifColorType{0, 0, 0};
      out[x] = cv::Vec4b(c.Blue, c.Green, c.Red, 255);
    }
  }
  return bgra;
}

}  // namespace

cv::Mat decode_gif(std::span<const std::uint8_t> bytes, const std::string& what,
                   std::int64_t max_pixels) {
  GifSource source{bytes};
  int error = 0;
  const GifFile gif(DGifOpen(&source, gif_read_bytes, &error));
  if (!gif) gif_failed(what, error);
  if (std::int64_t{gif->SWidth} * gif->SHeight > max_pixels) {
    throw Error(ErrorCode::input, what + "over the pixel limit (--max-pixels)");
  }
  cv::Mat picture;
  int transparent = NO_TRANSPARENT_COLOR;
  for (GifRecordType record = UNDEFINED_RECORD_TYPE; record != TERMINATE_RECORD_TYPE;) {
    if (DGifGetRecordType(gif.get(), &record) != GIF_OK) {
      if (!picture.empty()) break;  // no trailer after the frame: viewers show it, so does this
      gif_failed(what, gif->Error);
    }
    if (record == EXTENSION_RECORD_TYPE) read_extension(gif.get(), transparent, what);
    if (record != IMAGE_DESC_RECORD_TYPE) continue;
    if (!picture.empty()) {
      throw Error(ErrorCode::input,
                  what + "animated GIF: charanim animates one still picture; pass one frame");
    }
    if (DGifGetImageDesc(gif.get()) != GIF_OK) gif_failed(what, gif->Error);
    const GifImageDesc& d = gif->Image;
    if (d.Width <= 0 || d.Height <= 0 || std::int64_t{d.Width} * d.Height > max_pixels) {
      throw Error(ErrorCode::input,
                  what + "its GIF frame is empty or over the pixel limit (--max-pixels)");
    }
    const ColorMapObject* map = d.ColorMap ? d.ColorMap : gif->SColorMap;
    if (!map) throw Error(ErrorCode::input, what + "the GIF has no colour table");
    picture = compose(gif.get(), map, read_indices(gif.get(), what), transparent);
  }
  if (picture.empty()) throw Error(ErrorCode::input, what + "the GIF holds no picture");
  cv::Mat alpha;
  cv::extractChannel(picture, alpha, 3);
  if (cv::countNonZero(alpha != 255) == 0)
    cv::cvtColor(picture, picture, cv::COLOR_BGRA2BGR);  // opaque
  return picture;
}

}  // namespace charanim::detail
