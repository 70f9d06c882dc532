#include "charanim/correspond/keypose.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"

namespace charanim {

namespace {

// dst = src mirrored inside `box` (a copy of src elsewhere).
cv::Mat mirrored_in_box(const cv::Mat& src, const cv::Rect& box) {
  cv::Mat out = src.clone();
  cv::flip(src(box), out(box), 1);
  return out;
}

// The part layer (A's pixels weighted by the part mask) mirrored inside the box and laid over
// the whole of A: "over" with straight alpha. Under the mirrored part lies A itself, so where
// the mirror does not cover what the part covered (hair that falls on one side only, a face
// not centred on its axis) B shows A's own pixels, never a hole down to the background plate.
void mirror_part_over_rest(const cv::Mat& bgr, const cv::Mat& alpha, const cv::Mat& mask,
                           const cv::Rect& box, cv::Mat* out_bgr, cv::Mat* out_alpha) {
  cv::Mat part_alpha(alpha.size(), CV_8UC1);
  for (int y = 0; y < alpha.rows; ++y) {
    const std::uint8_t* a = alpha.ptr<std::uint8_t>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    std::uint8_t* p = part_alpha.ptr<std::uint8_t>(y);
    for (int x = 0; x < alpha.cols; ++x) p[x] = static_cast<std::uint8_t>((a[x] * m[x] + 127) / 255);
  }
  const cv::Mat top_bgr = mirrored_in_box(bgr, box);
  const cv::Mat top_alpha = mirrored_in_box(part_alpha, box);
  *out_bgr = bgr.clone();
  *out_alpha = cv::Mat(alpha.size(), CV_8UC1);
  for (int y = 0; y < alpha.rows; ++y) {
    const cv::Vec3b* tc = top_bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* rc = bgr.ptr<cv::Vec3b>(y);
    const std::uint8_t* ta = top_alpha.ptr<std::uint8_t>(y);
    const std::uint8_t* ra = alpha.ptr<std::uint8_t>(y);
    cv::Vec3b* oc = out_bgr->ptr<cv::Vec3b>(y);
    std::uint8_t* oa = out_alpha->ptr<std::uint8_t>(y);
    for (int x = 0; x < alpha.cols; ++x) {
      const double at = ta[x] / 255.0, ar = ra[x] / 255.0 * (1 - at);
      const double ao = at + ar;
      oa[x] = static_cast<std::uint8_t>(std::lround(255 * ao));
      if (ao > 0) {
        for (int c = 0; c < 3; ++c) oc[x][c] = static_cast<std::uint8_t>(std::lround((tc[x][c] * at + rc[x][c] * ar) / ao));
      } else {
        oc[x] = rc[x];
      }
    }
  }
}

// A head mirrored in place of A's own: B = m′·mirror(A) + (1 − m′)·(1 − h)·A in premultiplied
// terms, where m is the part's soft mask, m′ its mirror and h the hard head (m = 255). Inside
// the mirrored head B is the mirror; where A's head was and the mirror's is not, B is
// transparent, so the plate shows there and not A's own head (hair would show twice); in the
// feather outside the head (the neck under the jaw) the mirrored and the unmirrored picture
// blend with weights that sum to one, so the seam keeps full coverage and no hard edge.
void mirror_head_in_place(const cv::Mat& bgr, const cv::Mat& alpha, const cv::Mat& mask,
                          const cv::Rect& box, cv::Mat* out_bgr, cv::Mat* out_alpha) {
  const cv::Mat top_bgr = mirrored_in_box(bgr, box);
  const cv::Mat top_alpha = mirrored_in_box(alpha, box);
  const cv::Mat top_mask = mirrored_in_box(mask, box);
  *out_bgr = bgr.clone();
  *out_alpha = cv::Mat(alpha.size(), CV_8UC1);
  for (int y = 0; y < alpha.rows; ++y) {
    const cv::Vec3b* tc = top_bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* rc = bgr.ptr<cv::Vec3b>(y);
    const std::uint8_t* ta = top_alpha.ptr<std::uint8_t>(y);
    const std::uint8_t* ra = alpha.ptr<std::uint8_t>(y);
    const std::uint8_t* tm = top_mask.ptr<std::uint8_t>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    cv::Vec3b* oc = out_bgr->ptr<cv::Vec3b>(y);
    std::uint8_t* oa = out_alpha->ptr<std::uint8_t>(y);
    for (int x = 0; x < alpha.cols; ++x) {
      const double wt = tm[x] / 255.0;
      const double wr = m[x] == 255 ? 0.0 : 1 - wt;
      const double at = wt * ta[x] / 255.0, ar = wr * ra[x] / 255.0;
      const double ao = at + ar;
      oa[x] = static_cast<std::uint8_t>(std::lround(255 * ao));
      if (ao > 0) {
        for (int c = 0; c < 3; ++c)
          oc[x][c] = static_cast<std::uint8_t>(std::lround((tc[x][c] * at + rc[x][c] * ar) / ao));
      }
    }
  }
}

// Premultiplied luminance (grey × coverage) of the picture, scaled by `scale`.
cv::Mat premultiplied_grey(const cv::Mat& bgr, const cv::Mat& coverage, double scale) {
  cv::Mat grey, a;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F);
  coverage.convertTo(a, CV_32F, 1.0 / 255);
  cv::Mat out = grey.mul(a);
  if (scale < 1) cv::resize(out, out, cv::Size(), scale, scale, cv::INTER_AREA);
  return out;
}

}  // namespace

cv::Rect symmetric_mirror_box(const cv::Mat& bgr, const cv::Mat& coverage, const cv::Rect& box) {
  CHARANIM_ASSERT(bgr.size() == coverage.size() && box.area() > 0);
  const int width = bgr.cols;
  // Work at most 160 px wide: the axis is a coarse, global property.
  const double scale = std::min(1.0, 160.0 / box.width);
  const cv::Mat p = premultiplied_grey(bgr, coverage, scale);
  const int y0 = static_cast<int>(box.y * scale);
  const int y1 = std::min(p.rows, static_cast<int>(std::ceil(box.br().y * scale)));
  const int x0 = static_cast<int>(box.x * scale);
  const int x1 = std::min(p.cols, static_cast<int>(std::ceil(box.br().x * scale)));
  // The mirror about axis c (in scaled pixels, half steps) maps x to 2c − x. Its cost is the mean
  // |A − mirrored A| of the premultiplied luminance over the part's rows and the box's columns:
  // what a plain cross-dissolve of A with that mirror would show.
  const double centre = (x0 + x1 - 1) / 2.0;
  const double reach = (x1 - x0) / 4.0;
  double best_cost = -1, best_axis = centre;
  for (double c = centre - reach; c <= centre + reach + 1e-9; c += 0.5) {
    double cost = 0;
    int count = 0;
    for (int y = y0; y < y1; ++y) {
      const float* row = p.ptr<float>(y);
      for (int x = x0; x < x1; ++x) {
        const int xm = static_cast<int>(std::lround(2 * c - x));
        const float other = xm >= 0 && xm < p.cols ? row[xm] : 0.f;
        cost += std::abs(row[x] - other);
        ++count;
      }
    }
    cost /= std::max(1, count);
    // Prefer the box's own centre among near ties (within 1 %).
    const double penalty = 1 + 0.01 * std::abs(c - centre) / std::max(1.0, reach);
    if (best_cost < 0 || cost * penalty < best_cost) {
      best_cost = cost * penalty;
      best_axis = c;
    }
  }
  return mirror_box_about((best_axis + 0.5) / scale - 0.5, box, width);
}

cv::Rect mirror_box_about(double axis, const cv::Rect& box, int width) {
  // A box centred on the axis (in full pixels) that covers `box` where the picture allows it.
  const double half = std::max(axis - box.x, box.br().x - 1 - axis);
  const double fit = std::min({half, axis, width - 1 - axis});
  const int left = static_cast<int>(std::ceil(axis - fit - 1e-9));
  const int right = static_cast<int>(std::floor(2 * axis - left + 1e-9));  // mirror of `left`
  if (right <= left) return box;
  return cv::Rect(left, box.y, right - left + 1, box.height);
}

KeyPoses make_mirror_poses(const Image& image, const Matte& matte, const MovingPart& part) {
  CHARANIM_ASSERT(matte.alpha.size() == image.size() && part.mask.size() == image.size());
  const cv::Rect inside = part.box & cv::Rect(0, 0, image.width(), image.height());
  CHARANIM_ASSERT(inside.area() > 0);
  // Mirror about the part's own axis of symmetry, not its box's centre line: a face turned a
  // little is not centred in its box, and mirroring about the box would also move it sideways.
  const cv::Mat part_coverage = part.kind == "whole" ? matte.alpha : matte.alpha.mul(part.mask, 1.0 / 255);
  const cv::Rect box = part.axis ? mirror_box_about(*part.axis, inside, image.width())
                                 : symmetric_mirror_box(image.bgr, part_coverage, inside);
  KeyPoses poses;
  poses.kind = KeyPoseKind::mirror;
  poses.part = part;
  poses.part.box = box;
  poses.a.bgr = image.bgr.clone();
  poses.a.alpha = matte.alpha.clone();
  if (part.face) {
    poses.face_a = part.face;
    poses.face_b = mirrored_landmarks(*part.face, box.x + (box.width - 1) / 2.0);
  }
  const cv::Mat flipped_bgr = mirrored_in_box(image.bgr, box);
  const cv::Mat flipped_alpha = mirrored_in_box(matte.alpha, box);
  if (part.kind == "whole") {
    // The whole character: B is the plain mirror inside the box.
    poses.b.bgr = flipped_bgr;
    poses.b.alpha = flipped_alpha;
  } else if (part.kind == "head") {
    mirror_head_in_place(image.bgr, matte.alpha, part.mask, box, &poses.b.bgr, &poses.b.alpha);
  } else {
    mirror_part_over_rest(image.bgr, matte.alpha, part.mask, box, &poses.b.bgr, &poses.b.alpha);
  }
  return poses;
}

KeyPoses make_two_picture_poses(const Image& a, const Matte& matte_a, const Image& b,
                                const Matte& matte_b) {
  if (a.size() != b.size()) {
    throw Error(ErrorCode::input, "the second pose is " + std::to_string(b.width()) + "x" +
                                      std::to_string(b.height()) + " but the picture is " +
                                      std::to_string(a.width()) + "x" + std::to_string(a.height()) +
                                      "; both poses must have the same size");
  }
  KeyPoses poses;
  poses.kind = KeyPoseKind::second_picture;
  poses.a = {a.bgr.clone(), matte_a.alpha.clone()};
  poses.b = {b.bgr.clone(), matte_b.alpha.clone()};
  poses.part.kind = "whole";
  poses.part.reason = "two pictures: the whole character moves";
  poses.part.mask = (matte_a.alpha > 0) | (matte_b.alpha > 0);
  poses.part.box = matte_a.box | matte_b.box;
  return poses;
}

}  // namespace charanim
