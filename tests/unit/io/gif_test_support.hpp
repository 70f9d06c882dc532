#pragma once
// Decoding GIFs with giflib for tests: what a player sees. Frames are composited onto the canvas
// as a player does (sub-rectangles, the transparent index, disposal), so rgb/alpha hold every
// frame whole.

#include <gif_lib.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <vector>

namespace charanim::test {

struct DecodedGif {
  bool ok = false;
  int width = 0, height = 0, frames = 0;
  int loop_count = -1;           // from NETSCAPE2.0 (0 = forever, n = repeats); -1 = no loop
                                 // extension (plays once)
  bool global_palette = false;   // the file has a global colour table
  std::vector<int> delays_cs;    // per frame
  std::vector<std::vector<std::uint8_t>> rgb;    // per frame, width × height × 3, composited
  std::vector<std::vector<std::uint8_t>> alpha;  // per frame, width × height, 0 or 255
};

inline DecodedGif decode_gif(const std::filesystem::path& p) {
  DecodedGif d;
  int err = 0;
  GifFileType* gif = DGifOpenFileName(p.c_str(), &err);
  if (!gif) return d;
  if (DGifSlurp(gif) != GIF_OK) {
    DGifCloseFile(gif, &err);
    return d;
  }
  d.ok = true;
  d.width = gif->SWidth;
  d.height = gif->SHeight;
  d.frames = gif->ImageCount;
  d.global_palette = gif->SColorMap != nullptr;
  const std::size_t n = static_cast<std::size_t>(gif->SWidth) * gif->SHeight;
  std::vector<std::uint8_t> canvas(3 * n, 0), coverage(n, 0);
  for (int i = 0; i < gif->ImageCount; ++i) {
    const SavedImage& img = gif->SavedImages[i];
    const GifImageDesc& desc = img.ImageDesc;
    const ColorMapObject* map = desc.ColorMap ? desc.ColorMap : gif->SColorMap;
    GraphicsControlBlock gcb{};
    gcb.TransparentColor = NO_TRANSPARENT_COLOR;
    const bool has_gcb = DGifSavedExtensionToGCB(gif, i, &gcb) == GIF_OK;
    d.delays_cs.push_back(has_gcb ? gcb.DelayTime : -1);
    if (!map) d.ok = false;
    for (int y = 0; map && y < desc.Height; ++y) {
      for (int x = 0; x < desc.Width; ++x) {
        const int cx = desc.Left + x, cy = desc.Top + y;
        if (cx >= gif->SWidth || cy >= gif->SHeight) continue;
        const int index = img.RasterBits[static_cast<std::size_t>(y) * desc.Width + x];
        if (index == gcb.TransparentColor) continue;
        const GifColorType c = map->Colors[index];
        const std::size_t q = static_cast<std::size_t>(cy) * gif->SWidth + cx;
        canvas[3 * q] = c.Red;
        canvas[3 * q + 1] = c.Green;
        canvas[3 * q + 2] = c.Blue;
        coverage[q] = 255;
      }
    }
    d.rgb.push_back(canvas);
    d.alpha.push_back(coverage);
    if (gcb.DisposalMode == DISPOSE_BACKGROUND) {
      for (int y = desc.Top; y < desc.Top + desc.Height && y < gif->SHeight; ++y) {
        for (int x = desc.Left; x < desc.Left + desc.Width && x < gif->SWidth; ++x) {
          const std::size_t q = static_cast<std::size_t>(y) * gif->SWidth + x;
          canvas[3 * q] = canvas[3 * q + 1] = canvas[3 * q + 2] = 0;
          coverage[q] = 0;
        }
      }
    }
    for (int e = 0; e + 1 < img.ExtensionBlockCount; ++e) {
      const ExtensionBlock& b = img.ExtensionBlocks[e];
      if (b.Function == APPLICATION_EXT_FUNC_CODE && b.ByteCount == 11 &&
          std::memcmp(b.Bytes, "NETSCAPE2.0", 11) == 0) {
        const ExtensionBlock& sub = img.ExtensionBlocks[e + 1];
        if (sub.ByteCount >= 3) d.loop_count = sub.Bytes[1] | (sub.Bytes[2] << 8);
      }
    }
  }
  DGifCloseFile(gif, &err);
  return d;
}

}  // namespace charanim::test
