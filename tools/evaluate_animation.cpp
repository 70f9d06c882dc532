// evaluate_animation: the deformation figures of METRICS.md over ../shared/data, through the
// whole `animate` pipeline with default options (frames rendered and discarded, --format null).
//
//   mirror  — portraits/ and composites/ in mirror mode, with ERBF (default) and with
//             `--warp rbf`: exit status, foldover_fraction, temporal jump, ghosting_mid,
//             crossdissolve_ghosting_mid and their ratio; then the median ratio over the
//             pictures whose cross-dissolve ghosting is at least 3 grey levels.
//   twopose — twopose/ in two-picture mode: mean EPE of the A → B field (`--flow-out`) against
//             the true flow over A's character (its true mask), beside OpenCV's DIS optical flow
//             (preset MEDIUM) on the same pair.
//
// Usage: evaluate_animation mirror|twopose [DATA_DIR] [--only SUBSTRING] [--no-detail]
//        [--kernels N] [--config FILE.json]   (these three change the options of every run)
//        [--error-pictures DIR]   (twopose: DIR/NAME.epe.png — A in grey with the end-point error
//                                  of charanim's field (left) and of DIS (right), 0 → 8 px and up
//                                  in the JET colour map)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "charanim/core/error.hpp"
#include "charanim/pipeline/animate.hpp"
#include "charanim/pipeline/config.hpp"
#include "kitti_flow.hpp"

namespace fs = std::filesystem;
using namespace charanim;

namespace {

AnimateOptions base_options;  // defaults, or as changed on the command line
fs::path error_pictures;      // twopose: where to write the error pictures (empty: none)

// A's grey picture with the end-point error (px, NaN outside the measured pixels) laid over it.
cv::Mat error_picture(const cv::Mat& grey, const cv::Mat& error) {
  cv::Mat scaled(error.size(), CV_8UC1), colour, base;
  for (int y = 0; y < error.rows; ++y)
    for (int x = 0; x < error.cols; ++x) {
      const float e = error.at<float>(y, x);
      scaled.at<std::uint8_t>(y, x) =
          std::isnan(e) ? 0 : cv::saturate_cast<std::uint8_t>(e * 255.0f / 8.0f);
    }
  cv::applyColorMap(scaled, colour, cv::COLORMAP_JET);
  cv::cvtColor(grey, base, cv::COLOR_GRAY2BGR);
  for (int y = 0; y < error.rows; ++y)
    for (int x = 0; x < error.cols; ++x)
      if (!std::isnan(error.at<float>(y, x))) base.at<cv::Vec3b>(y, x) = colour.at<cv::Vec3b>(y, x);
  return base;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<fs::path> pictures(const fs::path& dir, const std::string& only) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    if (f.find(".mask.") != std::string::npos || f.find(".ignore.") != std::string::npos) continue;
    if (!only.empty() && f.find(only) == std::string::npos) continue;
    const fs::path ext = e.path().extension();
    if (ext == ".png" || ext == ".jpg") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

struct Run {
  int exit_code = 0;
  std::string error;
  AnimateReport report;
  double seconds = 0;
};

Run run(const fs::path& input, const AnimateOptions& options) {
  Run r;
  NullProgress quiet;
  const auto start = std::chrono::steady_clock::now();
  try {
    r.report = animate_file(input, fs::path(), options, quiet);
  } catch (const Error& e) {
    r.exit_code = e.exit_code();
    r.error = e.what();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

std::string cell(const std::optional<double>& v, const char* format = "%.3f") {
  if (!v) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, *v);
  return buf;
}

int mirror(const fs::path& data, const std::string& only) {
  std::printf("## Mirror mode, default options (ERBF) and --warp rbf\n\n");
  std::printf("| picture | exit | part | foldover | temporal jump | ghosting | cross-dissolve | "
              "ratio ERBF | ratio RBF | s |\n|---|---:|---|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<double> ratios_erbf, ratios_rbf;
  int failures = 0, folding = 0, jumping = 0, total = 0;
  for (const char* set : {"portraits", "composites"}) {
    for (const fs::path& f : pictures(data / set, only)) {
      AnimateOptions options = base_options;
      options.format = OutputFormat::null;
      const Run e = run(f, options);
      options.warp = DeformerKind::rbf;
      const Run c = run(f, options);
      ++total;
      if (e.exit_code != 0) {
        ++failures;
        std::printf("| %s/%s | %d | %s | | | | | | | %.1f |\n", set, f.filename().string().c_str(),
                    e.exit_code, e.error.c_str(), e.seconds);
        std::fflush(stdout);
        continue;
      }
      const AnimateReport& r = e.report;
      const double cross = r.crossdissolve_ghosting_mid.value_or(NAN);
      std::optional<double> ratio_e, ratio_c;
      if (r.ghosting_mid && r.crossdissolve_ghosting_mid && cross > 0) ratio_e = *r.ghosting_mid / cross;
      if (c.exit_code == 0 && c.report.ghosting_mid && c.report.crossdissolve_ghosting_mid &&
          *c.report.crossdissolve_ghosting_mid > 0) {
        ratio_c = *c.report.ghosting_mid / *c.report.crossdissolve_ghosting_mid;
      }
      if (cross >= 3) {
        if (ratio_e) ratios_erbf.push_back(*ratio_e);
        if (ratio_c) ratios_rbf.push_back(*ratio_c);
      }
      if (r.foldover_fraction.value_or(1) > 0) ++folding;
      if (r.temporal_jump.value_or(0) > 4) ++jumping;
      std::printf("| %s/%s | 0 | %s | %s | %s | %s | %s | %s | %s | %.1f |\n", set,
                  f.filename().string().c_str(), r.part.c_str(),
                  cell(r.foldover_fraction, "%.4f").c_str(), cell(r.temporal_jump, "%.2f").c_str(),
                  cell(r.ghosting_mid, "%.2f").c_str(), cell(r.crossdissolve_ghosting_mid, "%.2f").c_str(),
                  cell(ratio_e).c_str(), cell(ratio_c).c_str(), e.seconds);
      std::fflush(stdout);
    }
  }
  std::printf("\n%d pictures: %d failed, %d with fold-over > 0, %d with temporal jump > 4\n", total,
              failures, folding, jumping);
  std::printf("median ghosting ratio (cross-dissolve >= 3, n = %zu): ERBF %.3f, RBF %.3f (n = %zu)\n",
              ratios_erbf.size(), median(ratios_erbf), median(ratios_rbf), ratios_rbf.size());
  return 0;
}

int twopose(const fs::path& data, const std::string& only) {
  const fs::path dir = data / "twopose";
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    const std::string suffix = ".gt.flow.png";
    if (f.size() > suffix.size() && f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0) {
      const std::string n = f.substr(0, f.size() - suffix.size());
      if (only.empty() || n.find(only) != std::string::npos) names.push_back(n);
    }
  }
  std::sort(names.begin(), names.end());
  std::printf("## Two-picture mode: EPE of the A → B field (--flow-out) against the true flow\n\n");
  std::printf("| pair | exit | EPE charanim px | EPE DIS px | pixels | s |\n|---|---:|---:|---:|---:|---:|\n");
  std::vector<double> ours, dis_all;
  const fs::path flo = fs::temp_directory_path() / ("charanim-evaluate-" + std::to_string(::getpid()) + ".flo");
  for (const std::string& n : names) {
    AnimateOptions options = base_options;
    options.format = OutputFormat::null;
    options.second_pose = dir / (n + ".B.png");
    options.flow_out = flo;
    const Run r = run(dir / (n + ".A.png"), options);
    cv::Mat grey_a = cv::imread((dir / (n + ".A.png")).string(), cv::IMREAD_GRAYSCALE);
    cv::Mat grey_b = cv::imread((dir / (n + ".B.png")).string(), cv::IMREAD_GRAYSCALE);
    cv::Mat dis;
    cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM)->calc(grey_a, grey_b, dis);
    const cv::Mat mask = cv::imread((dir / (n + ".A.mask.png")).string(), cv::IMREAD_GRAYSCALE);
    const tools::KittiFlow truth = tools::read_kitti_flow(dir / (n + ".gt.flow.png"));
    cv::Mat field;
    if (r.exit_code == 0) field = cv::readOpticalFlow(flo.string());
    double e_ours = 0, e_dis = 0;
    int count = 0;
    cv::Mat err_ours(mask.size(), CV_32FC1, cv::Scalar(NAN)),
        err_dis(mask.size(), CV_32FC1, cv::Scalar(NAN));
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x) {
        if (mask.at<std::uint8_t>(y, x) < 128) continue;
        const auto t = truth.at(x, y);
        if (!t) continue;
        ++count;
        const cv::Vec2f d = dis.at<cv::Vec2f>(y, x);
        err_dis.at<float>(y, x) = std::hypot(d[0] - (*t)[0], d[1] - (*t)[1]);
        e_dis += err_dis.at<float>(y, x);
        if (!field.empty()) {
          const cv::Vec2f f = field.at<cv::Vec2f>(y, x);
          err_ours.at<float>(y, x) = std::hypot(f[0] - (*t)[0], f[1] - (*t)[1]);
          e_ours += err_ours.at<float>(y, x);
        }
      }
    if (!error_pictures.empty()) {
      cv::Mat sheet;
      cv::hconcat(error_picture(grey_a, err_ours), error_picture(grey_a, err_dis), sheet);
      cv::imwrite((error_pictures / (n + ".epe.png")).string(), sheet);
    }
    e_dis /= std::max(1, count);
    e_ours /= std::max(1, count);
    dis_all.push_back(e_dis);
    if (r.exit_code == 0) ours.push_back(e_ours);
    std::printf("| %s | %d | %s | %.3f | %d | %.1f |\n", n.c_str(), r.exit_code,
                r.exit_code == 0 ? cell(e_ours).c_str() : r.error.c_str(), e_dis, count, r.seconds);
    std::fflush(stdout);
  }
  std::error_code ec;
  fs::remove(flo, ec);
  double mo = 0, md = 0;
  for (double v : ours) mo += v;
  for (double v : dis_all) md += v;
  std::printf("\nmean EPE over %zu pairs: charanim %.3f px, DIS (MEDIUM) %.3f px over %zu pairs\n",
              ours.size(), ours.empty() ? NAN : mo / ours.size(), md / std::max<std::size_t>(1, dis_all.size()),
              dis_all.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: evaluate_animation mirror|twopose [DATA_DIR] [--only SUBSTRING]\n");
    return 2;
  }
  const std::string mode = argv[1];
  fs::path data = CHARANIM_SHARED_DATA;
  std::string only;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--only" && i + 1 < argc) {
      only = argv[++i];
    } else if (a == "--no-detail") {
      base_options.detail = false;
    } else if (a == "--kernels" && i + 1 < argc) {
      base_options.fit.kernels = std::stoi(argv[++i]);
    } else if (a == "--error-pictures" && i + 1 < argc) {
      error_pictures = argv[++i];
      fs::create_directories(error_pictures);
    } else if (a == "--config" && i + 1 < argc) {
      load_config_file(argv[++i], base_options);
    } else {
      data = a;
    }
  }
  try {
    if (mode == "mirror") return mirror(data, only);
    if (mode == "twopose") return twopose(data, only);
  } catch (const Error& e) {
    std::fprintf(stderr, "evaluate_animation: %s\n", e.what());
    return e.exit_code();
  }
  std::fprintf(stderr, "evaluate_animation: unknown mode '%s' (mirror or twopose)\n", mode.c_str());
  return 2;
}
