#include "charanim/pipeline/handle_pose.hpp"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "charanim/contour/contour.hpp"
#include "charanim/core/error.hpp"
#include "charanim/warp/inverse_map.hpp"

namespace charanim {

HandlePoses make_handle_poses(const Image& image, const Matte& matte, const std::vector<Handle>& handles,
                              const ErbfOptions& fit, int step) {
  CHARANIM_ASSERT(!handles.empty() && step >= 1);
  const Eigen::Index n = static_cast<Eigen::Index>(handles.size());
  Anchors h;
  h.from.resize(n, 2);
  h.to.resize(n, 2);
  h.weight = Eigen::VectorXd::Ones(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    h.from.row(i) = handles[static_cast<std::size_t>(i)].from.transpose();
    h.to.row(i) = handles[static_cast<std::size_t>(i)].to.transpose();
  }
  ErbfOptions handle_fit = fit;
  // A handle fit has no more kernels than handles: each handle pulls its own neighbourhood.
  if (handle_fit.kernels == 0 || handle_fit.kernels > n) handle_fit.kernels = static_cast<int>(n);
  const ErbfField field = fit_erbf(h, handle_fit);
  const cv::Mat displacement = field.displacement_on_grid(image.size());
  const cv::Mat map = inverse_warp_map(displacement, 1.0);

  HandlePoses out;
  out.poses.kind = KeyPoseKind::handles;
  out.poses.a = {image.bgr.clone(), matte.alpha.clone()};
  out.poses.b.bgr = remap_layer(image.bgr, map);
  out.poses.b.alpha = remap_layer(matte.alpha, map);
  out.poses.part.kind = "whole";
  out.poses.part.reason = "handles move the whole character";
  out.poses.part.mask = matte.alpha > 0;
  out.poses.part.box = matte.box;

  // Anchors of the animation: the handles, the silhouette and an interior grid, each moved by
  // the handle field, so that the animation's fit reproduces the handle pose.
  Anchors samples;
  std::vector<Eigen::Vector2d> points;
  const Contour silhouette = trace_outer_contour(matte.alpha);
  const int count = std::max(16, static_cast<int>(perimeter(silhouette) / 4.0));
  const Contour sil = resample_closed(silhouette, count);
  for (Eigen::Index i = 0; i < sil.rows(); ++i) points.push_back(sil.row(i).transpose());
  for (int y = step / 2; y < image.height(); y += step)
    for (int x = step / 2; x < image.width(); x += step)
      if (matte.alpha.at<std::uint8_t>(y, x) >= 128) points.emplace_back(x, y);
  const Eigen::Index m = static_cast<Eigen::Index>(points.size());
  samples.from.resize(m, 2);
  for (Eigen::Index i = 0; i < m; ++i) samples.from.row(i) = points[static_cast<std::size_t>(i)].transpose();
  samples.to = samples.from + field.evaluate(samples.from);
  samples.weight = Eigen::VectorXd::Ones(m);
  out.anchors = h;
  out.anchors.weight.setConstant(2.0);
  out.anchors.append(samples);
  return out;
}

}  // namespace charanim
