#include "charanim/pipeline/inspect.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"
#include "charanim/io/image_io.hpp"
#include "charanim/pipeline/prepare.hpp"

namespace charanim {
namespace fs = std::filesystem;

namespace {

// One colour per AnchorSource, in its order.
const cv::Scalar kSourceColour[kAnchorSources] = {
    {255, 160, 0},    // silhouette: blue
    {0, 0, 255},      // block: red
    {0, 200, 0},      // flow: green
    {160, 160, 160},  // ring: grey
    {255, 255, 255},  // still: white
    {255, 0, 255},    // handle: magenta
    {0, 255, 255},    // landmark: yellow
};

struct Style {
  int thin, thick;
  double font;
};

Style style_for(cv::Size size) {
  const double s = std::max(size.width, size.height) / 600.0;
  return {std::max(1, static_cast<int>(std::lround(s))), std::max(2, static_cast<int>(std::lround(3 * s))),
          std::max(0.4, 0.5 * s)};
}

cv::Mat dimmed(const cv::Mat& bgr, double keep = 0.45) {
  cv::Mat out;
  bgr.convertTo(out, -1, keep, 255 * (1 - keep) * 0.3);
  return out;
}

cv::Point pt(const Eigen::Vector2d& p) { return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))}; }

void draw_contour(cv::Mat& img, const Contour& c, const cv::Scalar& colour, int width) {
  std::vector<cv::Point> pts;
  for (Eigen::Index i = 0; i < c.rows(); ++i) pts.push_back(pt(c.row(i).transpose()));
  if (pts.size() >= 2) cv::polylines(img, pts, true, colour, width, cv::LINE_AA);
}

void label(cv::Mat& img, const std::string& text, cv::Point at, const Style& st, const cv::Scalar& colour) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, st.font, cv::Scalar(0, 0, 0), st.thin + 2, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, st.font, colour, st.thin, cv::LINE_AA);
}

cv::Scalar hue(int i) {
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((i * 47) % 180, 220, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

void draw_blocks(cv::Mat& img, const std::vector<FeatureBlock>& blocks, const std::vector<Contour>& contours,
                 const Style& st, bool scores) {
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const FeatureBlock& b = blocks[i];
    const Contour& c = contours[static_cast<std::size_t>(b.contour)];
    std::vector<cv::Point> run;
    for (int k = 0; k < b.count; ++k) run.push_back(pt(c.row(((b.first + k) % c.rows() + c.rows()) % c.rows()).transpose()));
    cv::polylines(img, run, false, hue(static_cast<int>(i)), st.thick, cv::LINE_AA);
    char text[64];
    if (scores) std::snprintf(text, sizeof text, "%zu: %.2f", i, b.score);
    else std::snprintf(text, sizeof text, "%zu", i);
    label(img, text, pt(b.position) + cv::Point(st.thick * 2, -st.thick * 2), st, hue(static_cast<int>(i)));
  }
}

// The output folder, made (with its parents) when it does not exist yet.
void make_folder(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) {
    throw Error(ErrorCode::input, "cannot write into '" + dir.string() +
                                      "': " + (ec ? ec.message() : std::string("not a folder")));
  }
}

cv::Point title_at(const Style& st) { return cv::Point(st.thick, static_cast<int>(24 * st.font)); }

// The face the landmarks were read on: its box, the 68 points and the mirror axis; for a dlib
// head the region's outline and the seam it is cut along under the jaw.
void draw_face(cv::Mat& img, const Preparation& prep, const Style& st) {
  const MovingPart& part = prep.poses.part;
  if (!part.seam.empty()) {
    std::vector<std::vector<cv::Point>> outline;
    cv::findContours(part.mask >= 128, outline, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    cv::drawContours(img, outline, -1, cv::Scalar(0, 255, 255), st.thin, cv::LINE_AA);
    cv::polylines(img, part.seam, false, cv::Scalar(255, 0, 255), st.thick, cv::LINE_AA);
  }
  if (!prep.poses.face_a) return;
  const Face& face = *prep.poses.face_a;
  cv::rectangle(img, cv::Rect(face.box), cv::Scalar(255, 255, 0), st.thin);
  for (const Eigen::Vector2d& p : face.landmarks) {
    cv::circle(img, pt(p), st.thin + 1, cv::Scalar(0, 0, 255), cv::FILLED, cv::LINE_AA);
  }
  if (part.axis) {
    const int x = static_cast<int>(std::lround(*part.axis));
    const int top = static_cast<int>(face.box.y), bottom = static_cast<int>(face.box.br().y);
    for (int y = top; y < bottom; y += 4 * st.thick) {
      cv::line(img, {x, y}, {x, std::min(bottom, y + 2 * st.thick)}, cv::Scalar(255, 255, 0),
               st.thin, cv::LINE_AA);
    }
  }
}

// 1: matte outline, box and moving part.
cv::Mat matte_picture(const Preparation& prep, const Style& st) {
  cv::Mat img = prep.image.bgr.clone();
  cv::Mat tint(img.size(), CV_8UC3, cv::Scalar(0, 220, 255));
  cv::Mat part_mask = prep.poses.part.mask >= 128;
  cv::Mat blended;
  cv::addWeighted(img, 0.7, tint, 0.3, 0, blended);
  blended.copyTo(img, part_mask);
  std::vector<std::vector<cv::Point>> outline;
  cv::findContours(prep.matte.alpha >= 128, outline, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::drawContours(img, outline, -1, cv::Scalar(0, 255, 0), st.thin, cv::LINE_AA);
  cv::rectangle(img, prep.matte.box, cv::Scalar(255, 0, 0), st.thin);
  cv::rectangle(img, prep.poses.part.box, cv::Scalar(0, 200, 255), st.thin);
  draw_face(img, prep, st);
  label(img,
        "matte: " + prep.matte.source + "; part: " + prep.poses.part.kind + " (" +
            prep.poses.part.reason + ")",
        title_at(st), st, cv::Scalar(255, 255, 255));
  return img;
}

// 2: regions and contours of A.
cv::Mat regions_picture(const Preparation& prep, const Correspondence* corr, const Style& st) {
  cv::Mat img = dimmed(prep.image.bgr);
  if (!prep.matte.regions.empty()) {
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const int k = prep.matte.regions.at<int>(y, x);
        if (k <= 0) continue;
        const cv::Scalar c = hue(k);
        cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
        for (int ch = 0; ch < 3; ++ch) p[ch] = static_cast<std::uint8_t>(0.5 * p[ch] + 0.5 * c[ch]);
      }
  }
  if (corr) {
    for (std::size_t i = 0; i < corr->contours_a.size(); ++i) {
      draw_contour(img, corr->contours_a[i],
                   i == 0 ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 255, 255), st.thin);
    }
  }
  label(img, prep.matte.regions.empty() ? "no region map; silhouette only" : "regions and contours",
        title_at(st), st, cv::Scalar(255, 255, 255));
  return img;
}

// 3: feature blocks with scores.
cv::Mat blocks_picture(const Preparation& prep, const Correspondence& corr, const Style& st) {
  cv::Mat img = dimmed(prep.image.bgr);
  for (const Contour& c : corr.contours_a) draw_contour(img, c, cv::Scalar(200, 200, 200), st.thin);
  draw_blocks(img, corr.blocks_a, corr.contours_a, st, true);
  return img;
}

// 4: A | B with lines between matched blocks.
cv::Mat matches_picture(const Preparation& prep, const Correspondence& corr, const Style& st) {
  const cv::Mat& picture = prep.image.bgr;
  cv::Mat a = dimmed(picture), b = dimmed(prep.poses.b.bgr);
  for (const Contour& c : corr.contours_a) draw_contour(a, c, cv::Scalar(200, 200, 200), st.thin);
  for (const Contour& c : corr.contours_b) draw_contour(b, c, cv::Scalar(200, 200, 200), st.thin);
  draw_blocks(a, corr.blocks_a, corr.contours_a, st, false);
  draw_blocks(b, corr.blocks_b, corr.contours_b, st, false);
  cv::Mat img;
  cv::hconcat(a, b, img);
  const cv::Point offset(picture.cols, 0);
  for (const BlockMatch& m : corr.matching.matches) {
    const cv::Point pa = pt(corr.blocks_a[static_cast<std::size_t>(m.a)].position);
    const cv::Point pb = pt(corr.blocks_b[static_cast<std::size_t>(m.b)].position) + offset;
    cv::line(img, pa, pb, hue(m.a), st.thin, cv::LINE_AA);
    if (m.mirrored) label(img, "mirrored", (pa + pb) / 2, st, hue(m.a));
  }
  label(img, "A", title_at(st), st, cv::Scalar(255, 255, 255));
  label(img, "B", offset + title_at(st), st, cv::Scalar(255, 255, 255));
  return img;
}

// 5: anchors with their displacement arrows, coloured by source.
cv::Mat anchors_picture(const Preparation& prep, const Correspondence* corr, const Style& st) {
  cv::Mat img = dimmed(prep.image.bgr);
  const Anchors& an = prep.anchors;
  for (Eigen::Index i = 0; i < an.size(); ++i) {
    const int s = static_cast<int>(corr ? corr->source[static_cast<std::size_t>(i)] : AnchorSource::handle);
    const cv::Point p0 = pt(an.from.row(i).transpose()), p1 = pt(an.to.row(i).transpose());
    if (p0 == p1) {
      cv::circle(img, p0, st.thin, kSourceColour[s], cv::FILLED, cv::LINE_AA);
    } else {
      cv::arrowedLine(img, p0, p1, kSourceColour[s], st.thin, cv::LINE_AA, 0, 0.2);
    }
  }
  int y = static_cast<int>(24 * st.font);
  for (int s = 0; s < kAnchorSources; ++s) {
    label(img, to_string(static_cast<AnchorSource>(s)), cv::Point(st.thick, y), st,
          kSourceColour[s]);
    y += static_cast<int>(28 * st.font);
  }
  return img;
}

// 6: the two key poses side by side.
cv::Mat poses_picture(const Preparation& prep) {
  cv::Mat img;
  cv::hconcat(prep.image.bgr, prep.poses.b.bgr, img);
  return img;
}

}  // namespace

std::vector<fs::path> inspect_file(const fs::path& input, const fs::path& dir, const AnimateOptions& options,
                                   Progress& progress) {
  ensure_valid(options);
  make_folder(dir);
  AnimateReport report;
  const Preparation prep = prepare_poses(input, dir / "inspect", options, progress, report);
  const Style st = style_for(prep.image.bgr.size());
  const Correspondence* corr = prep.correspondence ? &*prep.correspondence : nullptr;
  std::vector<fs::path> written;
  const auto save = [&](const std::string& name, const cv::Mat& img) {
    write_png(dir / name, img);
    written.push_back(dir / name);
  };
  save("1-matte.png", matte_picture(prep, st));
  save("2-regions.png", regions_picture(prep, corr, st));
  if (corr) save("3-blocks.png", blocks_picture(prep, *corr, st));
  if (corr) save("4-matches.png", matches_picture(prep, *corr, st));
  save("5-anchors.png", anchors_picture(prep, corr, st));
  save("6-poses.png", poses_picture(prep));
  return written;
}

}  // namespace charanim
