#include "charanim/warp/inverse_map.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> InverseMapOptions::validate() const {
  return check_range("inverse.lattice_step", lattice_step, 1, 64);
}

cv::Mat inverse_warp_map(const cv::Mat& displacement, double t, const InverseMapOptions& options) {
  return inverse_warp_map(displacement, t, options,
                          cv::Rect(0, 0, displacement.cols, displacement.rows));
}

namespace {

// At most this many fixed-point iterations x ← q − t·D(x) per lattice point, stopping once an
// iteration moves x less than kTolerancePx: far below what bilinear sampling can show. From the
// extrapolated start a handful suffice.
constexpr int kIterations = 12;
constexpr double kTolerancePx = 0.002;

// The inverse on the lattice: point (i, j), i = 0 … gw − 1, sits at the centre of output cell
// i − 1 of `roi`, q = roi.x + (i − 1)·step + (step − 1)/2. One extra point on each side keeps the
// upsampling's border outside the roi. Writes lattice (gh × gw, CV_32FC2).
void solve_lattice(const cv::Mat& displacement, double t, const InverseMapOptions& options,
                   const cv::Rect& roi, cv::Mat& lattice) {
  CHARANIM_ASSERT(displacement.type() == CV_32FC2 && options.lattice_step >= 1);
  CHARANIM_ASSERT(roi.area() > 0);
  const int step = options.lattice_step;
  const int gw = (roi.width + step - 1) / step + 2;
  const int gh = (roi.height + step - 1) / step + 2;
  const float tf = static_cast<float>(t);
  const float half = (step - 1) / 2.0f;
  const float tol2 = static_cast<float>(kTolerancePx * kTolerancePx);
  lattice.create(gh, gw, CV_32FC2);
  // Each point starts from the row's previous solutions extrapolated linearly (the inverse map is
  // smooth, so the start is within a fraction of a pixel), the row's first points from the first
  // iterate q − t·D(q). Same fixed point, several iterations fewer than a cold start.
  cv::parallel_for_(cv::Range(0, gh), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      cv::Vec2f* out = lattice.ptr<cv::Vec2f>(j);
      const float qy = static_cast<float>(roi.y + (j - 1) * step) + half;
      for (int i = 0; i < gw; ++i) {
        const float qx = static_cast<float>(roi.x + (i - 1) * step) + half;
        float x = qx, y = qy;
        if (i >= 2) {
          x = 2 * out[i - 1][0] - out[i - 2][0];
          y = 2 * out[i - 1][1] - out[i - 2][1];
        } else if (i == 1) {
          x = out[0][0] + static_cast<float>(step);
          y = out[0][1];
        }
        for (int k = 0; k < kIterations; ++k) {
          const cv::Vec2f d = sample_field(displacement, x, y);
          const float nx = qx - tf * d[0], ny = qy - tf * d[1];
          const float moved = (nx - x) * (nx - x) + (ny - y) * (ny - y);
          x = nx;
          y = ny;
          if (moved < tol2) break;
        }
        out[i] = cv::Vec2f(x, y);
      }
    }
  });
}

}  // namespace

cv::Mat inverse_warp_map(const cv::Mat& displacement, double t, const InverseMapOptions& options,
                         const cv::Rect& roi, WarpScratch* scratch) {
  WarpScratch local;
  WarpScratch& s = scratch ? *scratch : local;
  solve_lattice(displacement, t, options, roi, s.lattice);
  const int step = options.lattice_step;
  const cv::Mat& lattice = s.lattice;
  if (step == 1) return lattice(cv::Rect(1, 1, roi.width, roi.height)).clone();
  // Resizing by `step` maps output pixel X to lattice coordinate (X + ½)/step − ½: the lattice
  // at cell centres makes that exact bilinear interpolation.
  cv::resize(lattice, s.full, cv::Size(lattice.cols * step, lattice.rows * step), 0, 0,
             cv::INTER_LINEAR);
  const cv::Mat map = s.full(cv::Rect(step, step, roi.width, roi.height));
  return scratch ? map : map.clone();
}

cv::Mat remap_layer(const cv::Mat& layer, const cv::Mat& map) {
  cv::Mat out(map.size(), layer.type());
  remap_layer_into(layer, map, out);
  return out;
}

void remap_layer_into(const cv::Mat& layer, const cv::Mat& map, cv::Mat out, WarpScratch* scratch) {
  CHARANIM_ASSERT(map.type() == CV_32FC2 && out.size() == map.size() && out.type() == layer.type());
  WarpScratch local;
  WarpScratch& s = scratch ? *scratch : local;
  cv::convertMaps(map, cv::noArray(), s.fixed, s.fraction, CV_16SC2);
  cv::remap(layer, out, s.fixed, s.fraction, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

}  // namespace charanim
