// HEIC / HEIF / AVIF input through libheif (ISO/IEC 23008-12): the primary image, its alpha, the
// rotation and mirroring its irot / imir boxes ask for (libheif applies them) and its colour
// profile. High bit depths are reduced to 8 bits by libheif.

#include <libheif/heif.h>

#include <climits>
#include <cstring>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "colour_profile.hpp"
#include "readers.hpp"

namespace charanim::detail {
namespace {

struct ContextFree {
  void operator()(heif_context* c) const { heif_context_free(c); }
};
struct HandleRelease {
  void operator()(const heif_image_handle* h) const { heif_image_handle_release(h); }
};
struct ImageRelease {
  void operator()(const heif_image* i) const { heif_image_release(i); }
};
struct OptionsFree {
  void operator()(heif_decoding_options* o) const { heif_decoding_options_free(o); }
};
using Context = std::unique_ptr<heif_context, ContextFree>;
using Handle = std::unique_ptr<const heif_image_handle, HandleRelease>;
using HeifImage = std::unique_ptr<const heif_image, ImageRelease>;

[[noreturn]] void heif_failed(const std::string& what, const heif_error& e) {
  std::string reason = e.message && *e.message ? e.message : "libheif failed";
  while (!reason.empty() && (reason.back() == ' ' || reason.back() == '\n')) reason.pop_back();
  throw Error(ErrorCode::input, what + "the HEIF data is truncated or corrupt (" + reason + ")");
}

// The boxes parsed (no pixels decoded) and the primary image's handle; nullptr on failure, with
// the reason in `error`.
Handle open_primary(std::span<const std::uint8_t> bytes, Context& context, heif_error& error,
                    int max_side) {
  context.reset(heif_context_alloc());
  if (!context) throw Error(ErrorCode::internal, "libheif could not start");
  heif_context_set_maximum_image_size_limit(context.get(), max_side);
  error = heif_context_read_from_memory_without_copy(context.get(), bytes.data(), bytes.size(),
                                                     nullptr);
  if (error.code != heif_error_Ok) return nullptr;
  heif_image_handle* handle = nullptr;
  error = heif_context_get_primary_image_handle(context.get(), &handle);
  return Handle(error.code == heif_error_Ok ? handle : nullptr);
}

bool has_brand(std::span<const std::uint8_t> b, const char* brand) {
  const std::size_t box =
      b.size() >= 8 ? (std::size_t{b[0]} << 24 | b[1] << 16 | b[2] << 8 | b[3]) : 0;
  const std::size_t end = std::min(box, b.size());
  for (std::size_t pos = 8; pos + 4 <= end; pos += 4)
    if (pos != 12 && std::memcmp(&b[pos], brand, 4) == 0) return true;  // 12: minor version
  return false;
}

// The file's colour profile: an ICC profile as stored, or one made from an nclx box's primaries
// when they are not sRGB's (BT.709) nor unspecified; its transfer curve is taken as sRGB's.
std::string colour_profile(const heif_image_handle* handle) {
  const heif_color_profile_type type = heif_image_handle_get_color_profile_type(handle);
  if (type == heif_color_profile_type_prof || type == heif_color_profile_type_rICC) {
    std::string icc(heif_image_handle_get_raw_color_profile_size(handle), '\0');
    if (icc.empty() ||
        heif_image_handle_get_raw_color_profile(handle, icc.data()).code != heif_error_Ok)
      return {};
    return icc;
  }
  heif_color_profile_nclx* nclx = nullptr;
  if (type != heif_color_profile_type_nclx ||
      heif_image_handle_get_nclx_color_profile(handle, &nclx).code != heif_error_Ok || !nclx) {
    return {};
  }
  const std::unique_ptr<heif_color_profile_nclx, void (*)(heif_color_profile_nclx*)> owned(
      nclx, heif_nclx_color_profile_free);
  if (nclx->color_primaries == heif_color_primaries_ITU_R_BT_709_5 ||
      nclx->color_primaries == heif_color_primaries_unspecified) {
    return {};
  }
  const double primaries[6] = {nclx->color_primary_red_x,   nclx->color_primary_red_y,
                               nclx->color_primary_green_x, nclx->color_primary_green_y,
                               nclx->color_primary_blue_x,  nclx->color_primary_blue_y};
  const double white[2] = {nclx->color_primary_white_x, nclx->color_primary_white_y};
  return rgb_profile(primaries, white).value_or(std::string());
}

// The decoded interleaved RGB(A) plane as BGR(A).
cv::Mat to_bgr(const heif_image* image, bool alpha, const std::string& what) {
  int stride = 0;
  const std::uint8_t* plane =
      heif_image_get_plane_readonly(image, heif_channel_interleaved, &stride);
  const int width = heif_image_get_width(image, heif_channel_interleaved);
  const int height = heif_image_get_height(image, heif_channel_interleaved);
  if (!plane || width <= 0 || height <= 0 ||
      heif_image_get_bits_per_pixel_range(image, heif_channel_interleaved) != 8) {
    throw Error(ErrorCode::input, what + "libheif gave no 8-bit RGB picture");
  }
  const cv::Mat rgb(height, width, alpha ? CV_8UC4 : CV_8UC3, const_cast<std::uint8_t*>(plane),
                    static_cast<std::size_t>(stride));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, alpha ? cv::COLOR_RGBA2BGRA : cv::COLOR_RGB2BGR);
  return bgr;
}

}  // namespace

bool looks_like_heif(std::span<const std::uint8_t> b) {
  if (b.size() < 12 || std::memcmp(&b[4], "ftyp", 4) != 0) return false;
  const heif_filetype_result r =
      heif_check_filetype(b.data(), static_cast<int>(std::min<std::size_t>(b.size(), INT_MAX)));
  return r == heif_filetype_yes_supported || r == heif_filetype_yes_unsupported;
}

std::optional<ImageHeader> probe_heif(std::span<const std::uint8_t> bytes) {
  Context context;
  heif_error error{};
  const Handle handle = open_primary(bytes, context, error, INT_MAX);  // the caller checks the size
  if (!handle) return std::nullopt;
  const bool avif = has_brand(bytes, "avif") || has_brand(bytes, "avis");
  return ImageHeader{avif ? "avif" : "heif", heif_image_handle_get_width(handle.get()),
                     heif_image_handle_get_height(handle.get())};
}

HeifPicture decode_heif(std::span<const std::uint8_t> bytes, const std::string& what,
                        std::int64_t max_pixels) {
  Context context;
  heif_error error{};
  const Handle handle = open_primary(bytes, context, error,
                                     static_cast<int>(std::min<std::int64_t>(max_pixels, INT_MAX)));
  if (!handle) heif_failed(what, error);
  const std::int64_t width = heif_image_handle_get_width(handle.get());
  const std::int64_t height = heif_image_handle_get_height(handle.get());
  if (width <= 0 || height <= 0) throw Error(ErrorCode::input, what + "its HEIF header is invalid");
  if (width * height > max_pixels)
    throw Error(ErrorCode::input, what + "over the pixel limit (--max-pixels)");
  const bool alpha = heif_image_handle_has_alpha_channel(handle.get()) != 0;
  const std::unique_ptr<heif_decoding_options, OptionsFree> options(heif_decoding_options_alloc());
  options->convert_hdr_to_8bit = 1;
  heif_image* decoded = nullptr;
  error = heif_decode_image(handle.get(), &decoded, heif_colorspace_RGB,
                            alpha ? heif_chroma_interleaved_RGBA : heif_chroma_interleaved_RGB,
                            options.get());
  const HeifImage image(decoded);
  if (error.code != heif_error_Ok || !image) heif_failed(what, error);
  return {to_bgr(image.get(), alpha, what), colour_profile(handle.get())};
}

}  // namespace charanim::detail
