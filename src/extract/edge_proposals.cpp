#include "charanim/extract/edge_proposals.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edgeboxes.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/image.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> EdgeProposalOptions::validate() const {
  return check_range("proposals.count", count, 0, 20);
}

namespace {

constexpr int kSize = 100;            // long side of the copy they are found on: Edge Boxes' time grows fast
constexpr double kStep = 0.65;        // Edge Boxes' sliding-window step α (its default)
constexpr double kMinShare = 0.05;    // a box under this share of the picture is no character
constexpr double kMaxShare = 0.5;     // nor one over this share (the centred boxes cover that)
constexpr double kEdgeGain = 2.0;     // edges above half the strongest count as full edges
constexpr double kMaxOverlap = 0.5;   // a box overlapping a kept one more (IoU) is the same guess

}  // namespace

cv::Mat proposal_edges(const cv::Mat& bgr, double gain, cv::Mat* orientation) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && !bgr.empty());
  cv::Mat lab = to_lab(bgr);
  cv::GaussianBlur(lab, lab, cv::Size(0, 0), 1.0);
  std::vector<cv::Mat> channels;
  cv::split(lab, channels);
  // Per pixel, the gradient of the channel where it is largest.
  cv::Mat mag(bgr.size(), CV_32F, cv::Scalar(0)), gx_max(bgr.size(), CV_32F, cv::Scalar(0)),
      gy_max(bgr.size(), CV_32F, cv::Scalar(0));
  for (const cv::Mat& c : channels) {
    cv::Mat gx, gy, m;
    cv::Sobel(c, gx, CV_32F, 1, 0);
    cv::Sobel(c, gy, CV_32F, 0, 1);
    cv::magnitude(gx, gy, m);
    const cv::Mat larger = m > mag;
    m.copyTo(mag, larger);
    gx.copyTo(gx_max, larger);
    gy.copyTo(gy_max, larger);
  }
  double top = 0;
  cv::minMaxLoc(mag, nullptr, &top);
  cv::Mat edges(bgr.size(), CV_32F, cv::Scalar(0));
  if (top <= 0) {
    if (orientation) *orientation = edges.clone();
    return edges;
  }
  const cv::Mat e = cv::min(mag * (gain / top), 1.0);
  if (orientation) {
    // O = atan(E_yy · sign(−E_xy) / E_xx) mod π (the structured-edge front end of Edge Boxes).
    cv::Mat ex, ey, exx, exy, eyy;
    cv::Sobel(e, ex, CV_32F, 1, 0);
    cv::Sobel(e, ey, CV_32F, 0, 1);
    cv::Sobel(ex, exx, CV_32F, 1, 0);
    cv::Sobel(ex, exy, CV_32F, 0, 1);
    cv::Sobel(ey, eyy, CV_32F, 0, 1);
    orientation->create(bgr.size(), CV_32F);
    for (int y = 0; y < e.rows; ++y)
      for (int x = 0; x < e.cols; ++x) {
        const float a = std::atan2(eyy.at<float>(y, x) * (exy.at<float>(y, x) > 0 ? -1.f : 1.f),
                                   exx.at<float>(y, x));
        orientation->at<float>(y, x) = static_cast<float>(std::fmod(a + CV_PI, CV_PI));
      }
  }
  // Thin: keep a pixel only where it is no weaker than both neighbours across its gradient.
  for (int y = 1; y < e.rows - 1; ++y)
    for (int x = 1; x < e.cols - 1; ++x) {
      const float gx = gx_max.at<float>(y, x), gy = gy_max.at<float>(y, x);
      const float n = std::hypot(gx, gy) + 1e-9f;
      const int dx = static_cast<int>(std::lround(gx / n)), dy = static_cast<int>(std::lround(gy / n));
      const float v = e.at<float>(y, x);
      if (v >= e.at<float>(y + dy, x + dx) && v >= e.at<float>(y - dy, x - dx)) edges.at<float>(y, x) = v;
    }
  return edges;
}

std::vector<cv::Rect> edge_box_proposals(const cv::Mat& bgr, const EdgeProposalOptions& o) {
  ensure_valid(o);
  std::vector<cv::Rect> kept;
  if (o.count == 0) return kept;
  // Edge Boxes' time grows faster than the pixel count: it runs on a copy at kSize.
  const double scale = std::min(1.0, static_cast<double>(kSize) / std::max(bgr.cols, bgr.rows));
  cv::Mat small = bgr;
  if (scale < 1.0)
    cv::resize(bgr, small,
               cv::Size(std::max(1, static_cast<int>(std::lround(bgr.cols * scale))),
                        std::max(1, static_cast<int>(std::lround(bgr.rows * scale)))),
               0, 0, cv::INTER_AREA);
  cv::Mat orientation;
  const cv::Mat edges = proposal_edges(small, kEdgeGain, &orientation);
  if (cv::countNonZero(edges) == 0) return kept;
  cv::Ptr<cv::ximgproc::EdgeBoxes> boxes_of = cv::ximgproc::createEdgeBoxes();
  boxes_of->setAlpha(static_cast<float>(kStep));
  boxes_of->setMaxBoxes(30);  // ranked, after Edge Boxes' own non-maximum suppression
  boxes_of->setMinBoxArea(static_cast<float>(std::max(1.0, kMinShare * small.total())));
  std::vector<cv::Rect> found;
  boxes_of->getBoundingBoxes(edges, orientation, found);
  const double back_x = static_cast<double>(bgr.cols) / small.cols;
  const double back_y = static_cast<double>(bgr.rows) / small.rows;
  for (const cv::Rect& f : found) {
    const int sides = (f.x <= 1) + (f.y <= 1) + (f.x + f.width >= small.cols - 1) +
                      (f.y + f.height >= small.rows - 1);
    if (f.area() < kMinShare * small.total() || f.area() > kMaxShare * small.total() || sides > 1)
      continue;
    // In `bgr`'s pixels, a side on the frame stays on it.
    const int x0 = static_cast<int>(std::floor(f.x * back_x));
    const int y0 = static_cast<int>(std::floor(f.y * back_y));
    const int x1 = f.x + f.width >= small.cols
                       ? bgr.cols
                       : static_cast<int>(std::ceil((f.x + f.width) * back_x));
    const int y1 = f.y + f.height >= small.rows
                       ? bgr.rows
                       : static_cast<int>(std::ceil((f.y + f.height) * back_y));
    const cv::Rect b = cv::Rect(x0, y0, x1 - x0, y1 - y0) & cv::Rect(0, 0, bgr.cols, bgr.rows);
    // Boxes that overlap a kept one much are the same guess: the next distinct one is tried.
    const bool same = std::any_of(kept.begin(), kept.end(), [&](const cv::Rect& k) {
      return (k & b).area() > kMaxOverlap * (k | b).area();
    });
    if (same) continue;
    kept.push_back(b);
    if (static_cast<int>(kept.size()) == o.count) break;
  }
  return kept;
}

}  // namespace charanim
