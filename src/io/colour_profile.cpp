#include "colour_profile.hpp"

#include <lcms2.h>

#include <cstring>
#include <memory>
#include <type_traits>

#include <opencv2/core.hpp>

#include "charanim/core/error.hpp"

namespace charanim::detail {
namespace {

// Little CMS reports errors to a per-context handler; the first message is kept for the Error.
struct LcmsLog {
  std::string first;
};

void on_lcms_error(cmsContext context, cmsUInt32Number, const char* text) {
  auto* log = static_cast<LcmsLog*>(cmsGetContextUserData(context));
  if (log && log->first.empty() && text) log->first = text;
}

struct ContextDeleter {
  void operator()(cmsContext c) const { cmsDeleteContext(c); }
};
struct ProfileDeleter {
  void operator()(void* p) const { cmsCloseProfile(static_cast<cmsHPROFILE>(p)); }
};
struct TransformDeleter {
  void operator()(void* t) const { cmsDeleteTransform(static_cast<cmsHTRANSFORM>(t)); }
};
using Context = std::unique_ptr<std::remove_pointer_t<cmsContext>, ContextDeleter>;
using Profile = std::unique_ptr<void, ProfileDeleter>;
using Transform = std::unique_ptr<void, TransformDeleter>;

// The sRGB tone curve as an ICC parametric curve of type 4 (IEC 61966-2-1).
constexpr cmsFloat64Number kSrgbCurve[5] = {2.4, 1.0 / 1.055, 0.055 / 1.055, 1.0 / 12.92, 0.04045};

// Cameras and phones mostly embed sRGB itself ("sRGB IEC61966-2.1", "sRGB built-in"); converting
// sRGB to sRGB would only round the pixels differently.
bool is_srgb(cmsHPROFILE profile) {
  char description[64] = "";
  cmsGetProfileInfoASCII(profile, cmsInfoDescription, "en", "US", description, sizeof description);
  return std::strncmp(description, "sRGB", 4) == 0;
}

}  // namespace

void convert_to_srgb(cv::Mat& bgr, std::string_view icc, const std::string& what) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3);
  if (icc.empty() || bgr.empty()) return;
  LcmsLog log;
  const Context context(cmsCreateContext(nullptr, &log));
  if (!context) throw Error(ErrorCode::internal, "Little CMS could not start");
  cmsSetLogErrorHandlerTHR(context.get(), on_lcms_error);
  const auto corrupt = [&]() {
    return Error(ErrorCode::input,
                 what + "its ICC colour profile is corrupt (" +
                     (log.first.empty() ? std::string("Little CMS refuses it") : log.first) + ")");
  };
  const Profile source(cmsOpenProfileFromMemTHR(context.get(), icc.data(),
                                                static_cast<cmsUInt32Number>(icc.size())));
  if (!source) throw corrupt();
  const cmsColorSpaceSignature space = cmsGetColorSpace(source.get());
  if (space != cmsSigRgbData && space != cmsSigGrayData) return;
  if (space == cmsSigRgbData && is_srgb(source.get())) return;  // already sRGB: pixels kept as they are
  const Profile srgb(cmsCreate_sRGBProfileTHR(context.get()));
  const bool grey = space == cmsSigGrayData;
  const Transform transform(cmsCreateTransformTHR(context.get(), source.get(),
                                                  grey ? TYPE_GRAY_8 : TYPE_BGR_8, srgb.get(),
                                                  TYPE_BGR_8, INTENT_PERCEPTUAL, 0));
  if (!transform) throw corrupt();
  cv::Mat in = bgr;
  if (grey) cv::extractChannel(bgr, in, 0);
  cv::Mat out(bgr.size(), CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y) {
    cmsDoTransform(transform.get(), in.ptr(y), out.ptr(y), static_cast<cmsUInt32Number>(bgr.cols));
  }
  bgr = out;
}

std::optional<std::string> rgb_profile(const double primaries_xy[6], const double white_xy[2]) {
  const Context context(cmsCreateContext(nullptr, nullptr));
  if (!context) return std::nullopt;
  const cmsCIExyY white{white_xy[0], white_xy[1], 1.0};
  const cmsCIExyYTRIPLE primaries{{primaries_xy[0], primaries_xy[1], 1.0},
                                  {primaries_xy[2], primaries_xy[3], 1.0},
                                  {primaries_xy[4], primaries_xy[5], 1.0}};
  cmsToneCurve* curve = cmsBuildParametricToneCurve(context.get(), 4, kSrgbCurve);
  if (!curve) return std::nullopt;
  cmsToneCurve* curves[3] = {curve, curve, curve};
  const Profile profile(cmsCreateRGBProfileTHR(context.get(), &white, &primaries, curves));
  cmsFreeToneCurve(curve);
  if (!profile) return std::nullopt;
  cmsUInt32Number size = 0;
  if (!cmsSaveProfileToMem(profile.get(), nullptr, &size) || size == 0) return std::nullopt;
  std::string bytes(size, '\0');
  if (!cmsSaveProfileToMem(profile.get(), bytes.data(), &size)) return std::nullopt;
  return bytes;
}

}  // namespace charanim::detail
