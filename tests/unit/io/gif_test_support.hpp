#pragma once
// Decoding GIFs with giflib for tests: what a player sees.

#include <gif_lib.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <vector>

namespace charanim::test {

struct DecodedGif {
  bool ok = false;
  int width = 0, height = 0, frames = 0;
  int loop_count = -1;           // from NETSCAPE2.0; -1 = no loop extension (plays once)
  std::vector<int> delays_cs;    // per frame
  std::vector<std::vector<std::uint8_t>> rgb;  // per frame, width × height × 3 (frames drawn whole)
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
  for (int i = 0; i < gif->ImageCount; ++i) {
    const SavedImage& img = gif->SavedImages[i];
    const ColorMapObject* map = img.ImageDesc.ColorMap ? img.ImageDesc.ColorMap : gif->SColorMap;
    std::vector<std::uint8_t> rgb;
    if (map && img.ImageDesc.Width == gif->SWidth && img.ImageDesc.Height == gif->SHeight) {
      const std::size_t n = static_cast<std::size_t>(gif->SWidth) * gif->SHeight;
      rgb.resize(3 * n);
      for (std::size_t p = 0; p < n; ++p) {
        const GifColorType c = map->Colors[img.RasterBits[p]];
        rgb[3 * p] = c.Red;
        rgb[3 * p + 1] = c.Green;
        rgb[3 * p + 2] = c.Blue;
      }
    }
    d.rgb.push_back(std::move(rgb));
    GraphicsControlBlock gcb;
    d.delays_cs.push_back(DGifSavedExtensionToGCB(gif, i, &gcb) == GIF_OK ? gcb.DelayTime : -1);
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
