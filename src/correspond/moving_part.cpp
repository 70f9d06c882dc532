#include "charanim/correspond/moving_part.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "charanim/contour/contour.hpp"
#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {
namespace {

// Smallest face side searched, × the character box's short side: smaller finds are noise.
constexpr double kMinFaceFraction = 0.06;
// The head region around a detected face (the cascades frame the face, not hair and chin):
// width and height × the face's, centre raised by this × the face's height.
constexpr double kHeadWidth = 1.7;
constexpr double kHeadHeight = 1.9;
constexpr double kHeadRaise = 0.22;
// Soft edge of the part mask, × the part's short side: hides the seam where the part moves.
constexpr double kFeather = 0.08;

}  // namespace

std::optional<std::string> PartOptions::validate() const {
  if (mode == PartMode::rect && (rect.width <= 0 || rect.height <= 0 || rect.x < 0 || rect.y < 0 ||
                                 rect.width > INT_MAX - rect.x || rect.height > INT_MAX - rect.y)) {
    return std::string("part rectangle must have x, y ≥ 0, a positive width and height, and fit in int");
  }
  if (mode == PartMode::mask && (mask.empty() || mask.type() != CV_8UC1)) {
    return std::string("part mask must be a single-channel 8-bit picture");
  }
  return check_range("neck_ratio", neck_ratio, 0.0, 1.0);
}

PartOptions parse_part(const std::string& value) {
  PartOptions o;
  if (value == "auto") return o;
  if (value == "whole") {
    o.mode = PartMode::whole;
    return o;
  }
  if (!value.empty() && (std::isdigit(static_cast<unsigned char>(value[0])) || value[0] == '-') &&
      value.find(',') != std::string::npos) {
    std::stringstream s(value);
    int v[4];
    char comma = 0;
    if (!(s >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3]) || !s.eof() ||
        v[2] <= 0 || v[3] <= 0 || v[0] < 0 || v[1] < 0 ||
        v[2] > INT_MAX - v[0] || v[3] > INT_MAX - v[1]) {  // x + w, y + h must be ints
      throw Error(ErrorCode::usage, "--part '" + value + "': expected x,y,w,h with w, h > 0");
    }
    o.mode = PartMode::rect;
    o.rect = cv::Rect(v[0], v[1], v[2], v[3]);
    return o;
  }
  o.mode = PartMode::mask;  // the caller loads the mask file named by `value`
  return o;
}

namespace {

cv::Mat feathered(const cv::Mat& hard, double feather_px) {
  if (feather_px < 1) return hard.clone();
  // Full strength on the part itself, falling to zero over `feather_px` outside it.
  const int r = std::max(1, static_cast<int>(std::lround(feather_px / 2)));
  cv::Mat grown, soft;
  cv::dilate(hard, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  cv::GaussianBlur(grown, soft, cv::Size(4 * r + 1, 4 * r + 1), 0);
  return cv::max(soft, hard);
}

// Faces found by the frontal and profile cascades (profile both ways) inside `roi`, largest
// first.
std::vector<cv::Rect> cascade_faces(const cv::Mat& grey, const cv::Rect& roi, int min_side,
                                    const std::string& dir) {
  std::vector<cv::Rect> faces;
  for (const char* name : {"haarcascade_frontalface_alt2.xml", "haarcascade_profileface.xml"}) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    cv::CascadeClassifier cascade;
    if (!std::filesystem::exists(path) || !cascade.load(path)) continue;
    for (int flip = 0; flip < 2; ++flip) {
      cv::Mat view = grey(roi);
      cv::Mat img;
      if (flip) cv::flip(view, img, 1);
      else img = view;
      std::vector<cv::Rect> found;
      cascade.detectMultiScale(img, found, 1.1, 4, 0, cv::Size(min_side, min_side));
      for (cv::Rect f : found) {
        if (flip) f.x = img.cols - f.x - f.width;
        faces.push_back(f + roi.tl());
      }
      if (std::string(name).find("frontal") != std::string::npos) break;  // frontal is symmetric
    }
  }
  std::stable_sort(faces.begin(), faces.end(),
                   [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  return faces;
}

// A drawn character's head where no face cascade fires (a cartoon face is not a photographed
// one): the silhouette above its neck. Row by row over the filled silhouette, the neck is the
// narrowest row between 12 % and 55 % of the character's height at most `neck_ratio` × the
// widest row above it (the head) and × the widest row within 20 % of the height below it (the
// shoulders). Returns the head's mask (the silhouette above the neck), or empty when no row
// qualifies or the head is not between 5 % and 60 % of the character.
cv::Mat head_above_neck(const cv::Mat& alpha, const cv::Rect& box, double neck_ratio,
                        int* neck_row) {
  const cv::Mat filled = filled_silhouette(alpha);
  if (cv::countNonZero(filled) == 0) return {};
  const int h = box.height;
  if (h < 20) return {};
  std::vector<int> width(static_cast<std::size_t>(h));
  for (int r = 0; r < h; ++r)
    width[static_cast<std::size_t>(r)] =
        cv::countNonZero(filled(cv::Rect(box.x, box.y + r, box.width, 1)));
  int best = -1;
  for (int r = static_cast<int>(0.12 * h); r <= static_cast<int>(0.55 * h) && r < h; ++r) {
    const int w = width[static_cast<std::size_t>(r)];
    if (w <= 0) continue;
    const int above = *std::max_element(width.begin(), width.begin() + r);
    const int below = *std::max_element(
        width.begin() + r + 1, width.begin() + std::min(h, r + 1 + static_cast<int>(0.2 * h)));
    if (w > neck_ratio * above || w > neck_ratio * below) continue;
    if (best < 0 || w < width[static_cast<std::size_t>(best)]) best = r;
  }
  if (best < 0) return {};
  cv::Mat head = cv::Mat::zeros(alpha.size(), CV_8U);
  const cv::Rect top(box.x, box.y, box.width, best);
  head(top).setTo(255, alpha(top) > 0);
  const int area = cv::countNonZero(head), character = cv::countNonZero(alpha > 0);
  if (area < 0.05 * character || area > 0.6 * character) return {};
  *neck_row = box.y + best;
  return head;
}

// --part auto: the head of the largest detected face on the character, else the silhouette
// above its neck, else the whole character. Sets `part`'s kind and reason and the head in `hard`.
void automatic_part(const Image& image, const Matte& matte, const PartOptions& options,
                    MovingPart& part, cv::Mat& hard) {
  const cv::Rect frame(0, 0, image.width(), image.height());
  cv::Mat grey;
  cv::cvtColor(image.bgr, grey, cv::COLOR_BGR2GRAY);
  cv::equalizeHist(grey, grey);
  const int min_side = std::max(
      16, static_cast<int>(kMinFaceFraction * std::min(matte.box.width, matte.box.height)));
  const std::vector<cv::Rect> faces = cascade_faces(grey, matte.box & frame, min_side, options.cascade_dir);
  const int character = cv::countNonZero(matte.alpha >= 128);
  part.kind = "whole";
  part.reason = "no face detected inside the character";
  // The largest face whose head region is on the character and not all of it (a picture
  // may hold other faces: a portrait on the wall, a face printed on a shirt).
  for (std::size_t k = 0; k < faces.size(); ++k) {
    const cv::Rect& face = faces[k];
    cv::Mat head_mask = cv::Mat::zeros(image.size(), CV_8UC1);
    const cv::Point2d c(face.x + face.width / 2.0,
                        face.y + face.height / 2.0 - kHeadRaise * face.height);
    const cv::Size2d axes(kHeadWidth * face.width / 2.0,
                          kHeadHeight * face.height / 2.0);
    cv::ellipse(head_mask, cv::RotatedRect(c, cv::Size2f(2 * axes.width, 2 * axes.height), 0),
                255, cv::FILLED);
    head_mask &= matte.alpha > 0;
    const int head = cv::countNonZero(head_mask);
    if (head < 64) {
      if (k == 0) part.reason = "the detected face lies outside the character";
      continue;
    }
    if (head > 0.6 * character) {
      // A head that covers most of the character is the whole character.
      if (k == 0) part.reason = "a face fills most of the character";
      if (k == 0) break;
      continue;
    }
    hard = head_mask;
    part.kind = "head";
    part.detector = PartDetector::cascade;
    std::ostringstream s;
    s << "face detected at " << face.x << "," << face.y << "," << face.width << ","
      << face.height;
    part.reason = s.str();
    break;
  }
  int neck = 0;
  if (part.kind == "whole" && options.neck_ratio > 0) {
    if (cv::Mat head =
            head_above_neck(matte.alpha, matte.box & frame, options.neck_ratio, &neck);
        !head.empty()) {
      hard = head;
      part.kind = "head";
      part.detector = PartDetector::silhouette;
      part.reason = (faces.empty() ? "no face detected; " : "no face on the character; ") +
                    std::string("the silhouette above its neck at y = ") + std::to_string(neck);
    }
  }
}

}  // namespace

MovingPart choose_moving_part(const Image& image, const Matte& matte, const PartOptions& options) {
  ensure_valid(options);
  const cv::Rect frame(0, 0, image.width(), image.height());
  MovingPart part;
  cv::Mat hard = cv::Mat::zeros(image.size(), CV_8UC1);
  switch (options.mode) {
    case PartMode::whole:
      part.kind = "whole";
      part.reason = "--part whole";
      break;
    case PartMode::rect: {
      const cv::Rect r = options.rect & frame;
      if ((r & matte.box).area() == 0) {
        throw Error(ErrorCode::usage, "--part rectangle does not overlap the character");
      }
      hard(r).setTo(255);
      part.kind = "rect";
      part.reason = "--part rectangle";
      break;
    }
    case PartMode::mask: {
      if (options.mask.size() != image.size()) {
        throw Error(ErrorCode::usage, "--part mask is " + std::to_string(options.mask.cols) + "x" +
                                          std::to_string(options.mask.rows) +
                                          ", the picture is " + std::to_string(image.width()) +
                                          "x" + std::to_string(image.height()));
      }
      hard = options.mask >= 128;
      if (cv::countNonZero(hard & (matte.alpha >= 128)) == 0) {
        throw Error(ErrorCode::usage, "--part mask does not overlap the character");
      }
      part.kind = "mask";
      part.reason = "--part mask";
      break;
    }
    case PartMode::automatic:
      automatic_part(image, matte, options, part, hard);
      break;
  }
  if (part.kind == "whole") {
    hard = matte.alpha > 0;
    part.box = matte.box;
    part.mask = hard;  // the whole character: no seam to soften
    return part;
  }
  std::vector<cv::Point> pts;
  cv::findNonZero(hard, pts);
  part.box = cv::boundingRect(pts);
  part.mask = feathered(hard, kFeather * std::min(part.box.width, part.box.height));
  return part;
}

}  // namespace charanim
