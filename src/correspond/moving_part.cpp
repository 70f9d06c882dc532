#include "charanim/correspond/moving_part.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <iomanip>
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
// A dlib head (× the face box's width and height): how far the hair and headwear reach beside
// the jaw's ends and above the brows; the depth of the band under the jaw the cut runs in; the
// feather, which reaches about 1.5 × this past the cut. Band and feather end at about 0.11 face
// heights below the chin, above the body that stays from 0.15 on.
constexpr double kHeadReachSide = 0.6;
constexpr double kHeadReachUp = 1.6;
constexpr double kSeamBand = 0.05;
constexpr double kHeadFeather = 0.04;
// Cost of one row of depth into the band (grey levels): among equal cuts the one nearest the jaw.
constexpr float kSeamDepthCost = 1.0f;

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

cv::Point2d point(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

// The face polygon: the jaw 0–16, then the forehead above the brows 26…17, each brow point
// raised by the brow-to-nose-base distance (the facial thirds: hairline to brows ≈ brows to the
// base of the nose), along the nose base → brows direction so that a tilted face keeps its shape.
std::vector<cv::Point> face_polygon(const Face& face) {
  Eigen::Vector2d brows = Eigen::Vector2d::Zero();
  for (int k = 17; k <= 26; ++k) brows += face.landmarks[k];
  brows /= 10.0;
  const Eigen::Vector2d lift = brows - face.landmarks[33];
  std::vector<cv::Point> polygon;
  for (int k = 0; k <= 16; ++k) polygon.push_back(point(face.landmarks[k]));
  for (int k = 26; k >= 17; --k) polygon.push_back(point(face.landmarks[k] + lift));
  return polygon;
}

// The lower envelope of the jaw line 0–16 in columns first … last: the largest y where the
// polyline crosses the column, continued level beyond the jaw's leftmost and rightmost columns.
// Outward of jaw point 3 (13 on the other side) it is no higher than that point: the ears reach
// down to about the base of the nose (the facial thirds) and those points lie just below it, so
// both ears are above the cut.
std::vector<int> jaw_envelope(const FaceLandmarks& lm, int first, int last) {
  std::vector<double> low(static_cast<std::size_t>(last - first + 1), -1e30);
  double min_x = lm[0].x(), max_x = lm[0].x();
  for (int k = 0; k < 16; ++k) {
    const Eigen::Vector2d& a = lm[k];
    const Eigen::Vector2d& b = lm[k + 1];
    min_x = std::min(min_x, b.x());
    max_x = std::max(max_x, b.x());
    const int x0 = std::max(first, static_cast<int>(std::ceil(std::min(a.x(), b.x()))));
    const int x1 = std::min(last, static_cast<int>(std::floor(std::max(a.x(), b.x()))));
    for (int x = x0; x <= x1; ++x) {
      const double t = b.x() == a.x() ? 1.0 : (x - a.x()) / (b.x() - a.x());
      const double y = b.x() == a.x() ? std::max(a.y(), b.y()) : a.y() + t * (b.y() - a.y());
      double& v = low[static_cast<std::size_t>(x - first)];
      v = std::max(v, y);
    }
  }
  const int left = std::clamp(static_cast<int>(std::ceil(min_x)), first, last);
  const int right = std::clamp(static_cast<int>(std::floor(max_x)), first, last);
  std::vector<int> envelope(low.size());
  const bool frontal_order = lm[0].x() <= lm[16].x();  // label 0 on the picture's left
  const Eigen::Vector2d& left_ear = lm[frontal_order ? 3 : 13];
  const Eigen::Vector2d& right_ear = lm[frontal_order ? 13 : 3];
  for (int x = first; x <= last; ++x) {
    const int from = std::clamp(x, left, right);
    double y = low[static_cast<std::size_t>(from - first)];
    if (y < -1e29) y = std::max(lm[0].y(), lm[16].y());  // a jaw narrower than one column
    if (x <= left_ear.x()) y = std::max(y, left_ear.y());
    if (x >= right_ear.x()) y = std::max(y, right_ear.y());
    envelope[static_cast<std::size_t>(x - first)] = static_cast<int>(std::lround(y));
  }
  return envelope;
}

// |A − mirror(A)| at (x, y), premultiplied colour summed over the channels; the mirror of column
// x about `axis` is column round(2·axis − x). Off the picture: the largest difference.
float mirror_difference(const cv::Mat& bgr, const cv::Mat& alpha, int x, int y, double axis) {
  const int mx = static_cast<int>(std::lround(2 * axis - x));
  if (y < 0 || y >= bgr.rows || x < 0 || x >= bgr.cols || mx < 0 || mx >= bgr.cols) {
    return 3 * 255.0f;
  }
  const cv::Vec3b a = bgr.at<cv::Vec3b>(y, x), m = bgr.at<cv::Vec3b>(y, mx);
  const float wa = alpha.at<std::uint8_t>(y, x) / 255.0f,
              wm = alpha.at<std::uint8_t>(y, mx) / 255.0f;
  float d = 0;
  for (int c = 0; c < 3; ++c) d += std::abs(wa * a[c] - wm * m[c]);
  return d;
}

// The cut: in each column x of first … last one row guide[x] + k, 0 ≤ k < depth, k changing by
// at most one from column to column, of least total mirror_difference() (dynamic programming
// over the columns, as a stitching seam). Returns the rows, left to right.
std::vector<int> seam_rows(const cv::Mat& bgr, const cv::Mat& alpha, double axis, int first,
                           const std::vector<int>& guide, int depth) {
  const std::size_t n = guide.size(), d = static_cast<std::size_t>(depth);
  std::vector<float> total(n * d);
  std::vector<int> from(n * d, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int x = first + static_cast<int>(i);
    for (std::size_t k = 0; k < d; ++k) {
      float best = 0;
      int best_k = static_cast<int>(k);
      if (i > 0) {
        best = total[(i - 1) * d + k];
        for (std::size_t j : {k - 1, k + 1}) {  // k − 1 wraps to a huge value when k = 0
          if (j < d && total[(i - 1) * d + j] < best) {
            best = total[(i - 1) * d + j];
            best_k = static_cast<int>(j);
          }
        }
      }
      const int y = guide[i] + static_cast<int>(k);
      total[i * d + k] = best + mirror_difference(bgr, alpha, x, y, axis) + kSeamDepthCost * k;
      from[i * d + k] = best_k;
    }
  }
  std::size_t k = 0;
  for (std::size_t j = 1; j < d; ++j)
    if (total[(n - 1) * d + j] < total[(n - 1) * d + k]) k = j;
  std::vector<int> rows(n);
  for (std::size_t i = n; i-- > 0;) {
    rows[i] = guide[i] + static_cast<int>(k);
    k = static_cast<std::size_t>(from[i * d + k]);
  }
  return rows;
}

// The part of `candidate` connected to `seed` (both CV_8UC1 masks), `seed` included.
cv::Mat connected_to(const cv::Mat& candidate, const cv::Mat& seed) {
  cv::Mat labels;
  cv::connectedComponents(candidate | seed, labels, 8, CV_32S);
  std::vector<bool> keep;
  for (int y = 0; y < seed.rows; ++y) {
    const std::uint8_t* s = seed.ptr<std::uint8_t>(y);
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < seed.cols; ++x) {
      if (!s[x]) continue;
      if (static_cast<std::size_t>(l[x]) >= keep.size())
        keep.resize(static_cast<std::size_t>(l[x]) + 1);
      keep[static_cast<std::size_t>(l[x])] = true;
    }
  }
  cv::Mat out = cv::Mat::zeros(seed.size(), CV_8UC1);
  for (int y = 0; y < seed.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < seed.cols; ++x)
      if (l[x] > 0 && static_cast<std::size_t>(l[x]) < keep.size() &&
          keep[static_cast<std::size_t>(l[x])])
        o[x] = 255;
  }
  return out;
}

// Beside the face the cut runs level with the ears, through hair that falls on: a hard end there
// would leave a slab of mirrored hair over the picture's own. In the columns beyond the jaw the
// head's weight fades from the cut down to the chin's height, where the neck begins, through
// the character's pixels under the cut (head hair, not the body: the body starts below the chin).
void fade_hair_to_chin(const cv::Mat& alpha, HeadRegion& region, double jaw_left, double jaw_right,
                       double chin_y) {
  const int chin = std::min(alpha.rows - 1, static_cast<int>(std::lround(chin_y)));
  for (const cv::Point& cut : region.seam) {
    if (cut.x >= jaw_left && cut.x <= jaw_right) continue;
    if (cut.y < 0 || cut.y >= chin || !region.hard.at<std::uint8_t>(cut.y, cut.x)) continue;
    const double span = chin - cut.y;
    for (int y = cut.y + 1; y <= chin && alpha.at<std::uint8_t>(y, cut.x) >= 128; ++y) {
      const auto ramp = static_cast<std::uint8_t>(std::lround(254 * (1 - (y - cut.y) / span)));
      std::uint8_t& m = region.mask.at<std::uint8_t>(y, cut.x);
      m = std::max(m, ramp);
    }
  }
}

// The dlib face on the character as the head (head_region()); false when there is none.
bool dlib_head(const Image& image, const Matte& matte, const std::vector<Face>& faces,
               MovingPart& part) {
  const Face* face = face_on_character(faces, matte);
  if (!face) return false;
  const double axis = face_axis(*face);
  HeadRegion region = head_region(image.bgr, matte, *face, axis);
  if (cv::countNonZero(region.hard) < 64) return false;
  part.mask = std::move(region.mask);
  part.seam = std::move(region.seam);
  part.kind = "head";
  part.detector = PartDetector::dlib;
  part.face = *face;
  part.axis = axis;
  std::ostringstream s;
  s << "dlib face at " << std::lround(face->box.x) << "," << std::lround(face->box.y) << ","
    << std::lround(face->box.width) << "," << std::lround(face->box.height) << " (score "
    << std::fixed << std::setprecision(2) << face->score << ")";
  part.reason = s.str();
  return true;
}

// The largest cascade face whose head region is on the character and not all of it (a picture
// may hold other faces: a portrait on the wall, a face printed on a shirt), grown to an ellipse
// around it. Sets the head in `hard`; `part`'s reason says why when there is none. Returns
// whether any face was detected.
bool cascade_head(const Image& image, const Matte& matte, const PartOptions& options,
                  MovingPart& part, cv::Mat& hard) {
  const cv::Rect frame(0, 0, image.width(), image.height());
  cv::Mat grey;
  cv::cvtColor(image.bgr, grey, cv::COLOR_BGR2GRAY);
  cv::equalizeHist(grey, grey);
  const int min_side = std::max(
      16, static_cast<int>(kMinFaceFraction * std::min(matte.box.width, matte.box.height)));
  const std::vector<cv::Rect> faces = cascade_faces(grey, matte.box & frame, min_side, options.cascade_dir);
  const int character = cv::countNonZero(matte.alpha >= 128);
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
  return !faces.empty();
}

// --part auto: the dlib face on the character, else the largest cascade face on it, else the
// silhouette above its neck, else the whole character. Sets `part`'s kind, detector and reason;
// the head in `hard`, or for a dlib head its soft mask in `part.mask`.
void automatic_part(const Image& image, const Matte& matte, const PartOptions& options,
                    const std::vector<Face>& faces, MovingPart& part, cv::Mat& hard) {
  if (dlib_head(image, matte, faces, part)) return;
  const std::string note = faces.empty() ? "" : "the dlib face lies off the character; ";
  part.kind = "whole";
  part.reason = "the cascades found no face inside the character";
  const bool any_face = cascade_head(image, matte, options, part, hard);
  int neck = 0;
  const cv::Rect frame(0, 0, image.width(), image.height());
  if (part.kind == "whole" && options.neck_ratio > 0) {
    if (cv::Mat head =
            head_above_neck(matte.alpha, matte.box & frame, options.neck_ratio, &neck);
        !head.empty()) {
      hard = head;
      part.kind = "head";
      part.detector = PartDetector::silhouette;
      part.reason = (any_face ? "the cascades found no face on the character; "
                              : "the cascades found no face; ") +
                    std::string("the silhouette above its neck at y = ") + std::to_string(neck);
    }
  }
  part.reason = note + part.reason;
}

}  // namespace

const Face* face_on_character(const std::vector<Face>& faces, const Matte& matte) {
  const Face* best = nullptr;
  for (const Face& face : faces) {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& p : face.landmarks) centre += p;
    centre /= kFaceLandmarks;
    const int x = static_cast<int>(std::lround(centre.x())),
              y = static_cast<int>(std::lround(centre.y()));
    if (x < 0 || y < 0 || x >= matte.alpha.cols || y >= matte.alpha.rows) continue;
    if (matte.alpha.at<std::uint8_t>(y, x) < 128) continue;
    if (!best || face.score > best->score) best = &face;
  }
  return best;
}

double face_axis(const Face& face) {
  double sum = 0;
  for (int k = 0; k <= 7; ++k) sum += 0.5 * (face.landmarks[k].x() + face.landmarks[16 - k].x());
  return sum / 8.0;
}

HeadRegion head_region(const cv::Mat& bgr, const Matte& matte, const Face& face, double axis) {
  CHARANIM_ASSERT(bgr.type() == CV_8UC3 && matte.alpha.size() == bgr.size());
  HeadRegion region;
  region.hard = cv::Mat::zeros(bgr.size(), CV_8UC1);
  region.mask = region.hard.clone();
  const FaceLandmarks& lm = face.landmarks;
  const double w = face.box.width, h = face.box.height;
  double jaw_left = lm[0].x(), jaw_right = lm[0].x();
  for (int k = 1; k <= 16; ++k) {
    jaw_left = std::min(jaw_left, lm[k].x());
    jaw_right = std::max(jaw_right, lm[k].x());
  }
  const int first = std::max(0, static_cast<int>(std::floor(jaw_left - kHeadReachSide * w)));
  const int last =
      std::min(bgr.cols - 1, static_cast<int>(std::ceil(jaw_right + kHeadReachSide * w)));
  if (first > last) return region;
  // The cut, and everything above it in its columns.
  const std::vector<int> guide = jaw_envelope(lm, first, last);
  const int depth = std::max(1, static_cast<int>(std::lround(kSeamBand * h)));
  const std::vector<int> rows = seam_rows(bgr, matte.alpha, axis, first, guide, depth);
  cv::Mat above = cv::Mat::zeros(bgr.size(), CV_8UC1);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const int x = first + static_cast<int>(i), bottom = std::min(rows[i], bgr.rows - 1);
    if (bottom >= 0) above(cv::Rect(x, 0, 1, bottom + 1)).setTo(255);
    region.seam.emplace_back(x, rows[i]);
  }
  // The reach: the cut's columns below the brows, an ellipse over them above (hair, headwear).
  double brow_y = 0;
  for (int k = 17; k <= 26; ++k) brow_y += lm[k].y() / 10.0;
  cv::Mat reach = cv::Mat::zeros(bgr.size(), CV_8UC1);
  const cv::Point2f centre(static_cast<float>(0.5 * (first + last)), static_cast<float>(brow_y));
  cv::ellipse(reach,
              cv::RotatedRect(centre,
                              cv::Size2f(static_cast<float>(last - first + 1),
                                         static_cast<float>(2 * kHeadReachUp * h)),
                              0),
              255, cv::FILLED);
  const int top = std::clamp(static_cast<int>(std::lround(brow_y)), 0, bgr.rows);
  reach(cv::Rect(first, top, last - first + 1, bgr.rows - top)).setTo(255);
  // The face polygon and what of the character above the cut is connected to it.
  cv::Mat seed = cv::Mat::zeros(bgr.size(), CV_8UC1);
  cv::fillPoly(seed, std::vector<std::vector<cv::Point>>{face_polygon(face)}, 255);
  seed &= above;
  region.hard = connected_to(above & reach & (matte.alpha >= 128), seed);
  region.mask = feathered(region.hard, kHeadFeather * h);
  fade_hair_to_chin(matte.alpha, region, jaw_left, jaw_right, lm[8].y());
  return region;
}

MovingPart choose_moving_part(const Image& image, const Matte& matte, const PartOptions& options,
                              const std::vector<Face>& faces) {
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
      automatic_part(image, matte, options, faces, part, hard);
      break;
  }
  if (part.kind == "whole") {
    hard = matte.alpha > 0;
    part.box = matte.box;
    part.mask = hard;  // the whole character: no seam to soften
    return part;
  }
  std::vector<cv::Point> pts;
  if (!part.mask.empty()) {  // a dlib head comes feathered
    cv::findNonZero(part.mask, pts);
    part.box = cv::boundingRect(pts);
    return part;
  }
  cv::findNonZero(hard, pts);
  part.box = cv::boundingRect(pts);
  part.mask = feathered(hard, kFeather * std::min(part.box.width, part.box.height));
  return part;
}

}  // namespace charanim
