#include "charanim/render/background.hpp"

#include <algorithm>
#include <cmath>
#include <future>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <opencv2/xphoto/inpainting.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {
namespace {

// Long side at which the diffusion fill is solved: the fill is smooth, so a reduced copy loses
// nothing visible.
constexpr int kDiffusionSize = 512;
// Long side at which the exemplar patches are found: shift-map's cost grows fast with size.
constexpr int kExemplarSize = 256;
// The hole is the character grown by this × the long side, so that no edge colour is kept.
constexpr double kHoleGrow = 0.01;
// cv::inpaint's neighbourhood radius, in pixels at the reduced size.
constexpr double kInpaintRadius = 5;

}  // namespace

std::optional<std::string> BackgroundOptions::validate() const {
  if (plate.empty()) return std::string("background must not be empty");
  if (plate[0] == '#') {
    try {
      parse_plate(plate);
    } catch (const Error& e) {
      return std::string(e.what());
    }
  }
  if (fill != "exemplar" && fill != "telea") {
    return "background fill must be exemplar or telea, not \"" + fill + "\"";
  }
  return std::nullopt;
}

PlateSpec parse_plate(const std::string& plate) {
  PlateSpec spec;
  if (plate == "inpaint") return spec;
  if (plate == "keep") {
    spec.kind = PlateKind::keep;
    return spec;
  }
  if (plate == "transparent") {
    spec.kind = PlateKind::transparent;
    return spec;
  }
  if (!plate.empty() && plate[0] == '#') {
    const auto hex = [](char c) -> int {
      if (c >= '0' && c <= '9') return c - '0';
      if (c >= 'a' && c <= 'f') return c - 'a' + 10;
      if (c >= 'A' && c <= 'F') return c - 'A' + 10;
      return -1;
    };
    bool ok = plate.size() == 7;
    int v[6] = {0, 0, 0, 0, 0, 0};
    for (int i = 0; ok && i < 6; ++i) ok = (v[i] = hex(plate[static_cast<std::size_t>(i) + 1])) >= 0;
    if (!ok) {
      throw Error(ErrorCode::usage, "background colour '" + plate + "' is not of the form #rrggbb");
    }
    spec.kind = PlateKind::colour;
    spec.colour = cv::Scalar(16 * v[4] + v[5], 16 * v[2] + v[3], 16 * v[0] + v[1]);
    return spec;
  }
  spec.kind = PlateKind::image;
  spec.path = plate;
  return spec;
}

cv::Mat make_background_plate(const cv::Mat& bgr, const cv::Mat& alpha,
                              const BackgroundOptions& options, const cv::Mat& picture) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3);
  const PlateSpec spec = parse_plate(options.plate);
  switch (spec.kind) {
    case PlateKind::inpaint: return inpaint_background(bgr, alpha, options);
    case PlateKind::keep: return bgr.clone();
    case PlateKind::transparent: return cv::Mat(bgr.size(), CV_8UC4, cv::Scalar::all(0));
    case PlateKind::colour: return cv::Mat(bgr.size(), CV_8UC3, spec.colour);
    case PlateKind::image: {
      CHARANIM_ASSERT(!picture.empty() && picture.type() == CV_8UC3);
      const bool shrink = picture.cols > bgr.cols || picture.rows > bgr.rows;
      cv::Mat out;
      cv::resize(picture, out, bgr.size(), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
      return out;
    }
  }
  CHARANIM_ASSERT(false);
  return {};
}

namespace {

// `bgr` with the non-zero pixels of `hole` filled at `size` px long side (at most the picture's),
// by Telea's diffusion or, with `exemplar`, by shift-map inpainting (He & Sun, "Statistics of
// patch offsets for image completion", ECCV 2012; in CIE Lab, as xphoto expects for colour),
// then brought back to the picture's size.
cv::Mat filled_at(const cv::Mat& bgr, const cv::Mat& hole, int size, bool exemplar) {
  const double scale = std::min(1.0, static_cast<double>(size) / std::max(bgr.cols, bgr.rows));
  cv::Mat small, small_hole, filled;
  cv::resize(bgr, small, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::resize(hole, small_hole, small.size(), 0, 0, cv::INTER_NEAREST);
  cv::dilate(small_hole, small_hole, cv::Mat());
  const auto holes = static_cast<std::size_t>(cv::countNonZero(small_hole));
  if (exemplar && holes > 0 && holes < small_hole.total()) {  // else nothing to copy patches from
    cv::Mat lab, lab_filled;
    cv::cvtColor(small, lab, cv::COLOR_BGR2Lab);
    cv::xphoto::inpaint(lab, small_hole == 0, lab_filled, cv::xphoto::INPAINT_SHIFTMAP);
    cv::cvtColor(lab_filled, filled, cv::COLOR_Lab2BGR);
  } else {
    cv::inpaint(small, small_hole, filled, kInpaintRadius, cv::INPAINT_TELEA);
  }
  cv::Mat up;
  cv::resize(filled, up, bgr.size(), 0, 0, cv::INTER_CUBIC);
  return up;
}

}  // namespace

cv::Mat inpaint_background(const cv::Mat& bgr, const cv::Mat& alpha, const BackgroundOptions& o) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && alpha.type() == CV_8UC1 && alpha.size() == bgr.size());
  const int long_side = std::max(bgr.cols, bgr.rows);
  const int grow = std::max(1, static_cast<int>(std::lround(kHoleGrow * long_side)));
  cv::Mat hole;
  cv::dilate(alpha > 0, hole, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * grow + 1, 2 * grow + 1}));
  const int k = 2 * grow + 1;

  // The diffusion fill everywhere in the hole: along the character's edge (its soft band, the
  // ring around it) it continues the colours next to it, and that band shows in every frame,
  // the first one too. The exemplar fill only where the character is opaque, away from its
  // edge: hidden until the character moves off it, and then texture (rock, grass, hair) rather
  // than a smooth smear; patches copied from elsewhere would stand out as a seam in the band.
  // The two fills are independent: the exemplar one is found on a thread of its own meanwhile.
  cv::Mat core;
  std::future<cv::Mat> exemplar;
  if (o.fill == "exemplar") {
    cv::erode(alpha == 255, core, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    if (cv::countNonZero(core) > 0)
      exemplar = std::async(std::launch::async, filled_at, std::cref(bgr), std::cref(hole),
                            kExemplarSize, true);
  }
  cv::Mat fill = filled_at(bgr, hole, kDiffusionSize, false);
  if (exemplar.valid()) {
    const cv::Mat patches = exemplar.get();
    cv::Mat core_weight;  // 0 … 1: how much of the exemplar fill
    core.convertTo(core_weight, CV_32F, 1.0 / 255.0);
    cv::GaussianBlur(core_weight, core_weight, cv::Size(k, k), 0);
    core_weight.setTo(0, alpha != 255);
    for (int y = 0; y < bgr.rows; ++y) {
      const float* w = core_weight.ptr<float>(y);
      const cv::Vec3b* p = patches.ptr<cv::Vec3b>(y);
      cv::Vec3b* f = fill.ptr<cv::Vec3b>(y);
      for (int x = 0; x < bgr.cols; ++x) {
        if (w[x] <= 0) continue;
        for (int c = 0; c < 3; ++c)
          f[x][c] = cv::saturate_cast<std::uint8_t>(f[x][c] * (1 - w[x]) + p[x][c] * w[x]);
      }
    }
  }

  // Feather the seam: blend the filled plate in over a soft version of the hole.
  cv::Mat soft;
  hole.convertTo(soft, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(soft, soft, cv::Size(k, k), 0);
  cv::Mat plate(bgr.size(), CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* s = bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* f = fill.ptr<cv::Vec3b>(y);
    const float* w = soft.ptr<float>(y);
    const std::uint8_t* a = alpha.ptr<std::uint8_t>(y);
    cv::Vec3b* out = plate.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const float wx = a[x] > 0 ? 1.0f : w[x];  // fully filled under the character itself
      for (int c = 0; c < 3; ++c) {
        out[x][c] = cv::saturate_cast<std::uint8_t>(s[x][c] * (1 - wx) + f[x][c] * wx);
      }
    }
  }
  return plate;
}

}  // namespace charanim
