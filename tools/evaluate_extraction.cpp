// evaluate_extraction: runs the built `charanim extract` over a folder of NAME.(jpg|png) +
// NAME.mask.png pairs and prints, per image and as means, the IoU of the fully automatic matte
// beside that of cv::grabCut given the ground-truth mask's bounding box (5 iterations, the
// semi-automatic peer of METRICS.md "Extraction"), and both times in the same run.
//
//   evaluate_extraction FOLDER [--cli PATH] [--no-peer] [--only SUBSTRING] [--keep DIR]
//                       [--config FILE]   (FILE: passed to `charanim extract --config`)
//
// IoU = |P ∩ G| / |P ∪ G|, P = matte ≥ 128, G = mask ≥ 128, leaving out pixels marked in
// NAME.ignore.png when present. Images whose MANIFEST.tsv note (in FOLDER/..) says MULTI-SUBJECT
// are also summarised apart. The extraction time is the stage's own time from the report
// (timings_ms.extract); the process's wall time is printed too. A picture that cannot be read, or
// a mask or ignore file that cannot be read or is not the picture's size, stops the run with one
// line on stderr and exit 3 (as a missing folder or CLI).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fs = std::filesystem;

namespace {

struct Row {
  std::string name;
  cv::Size size;
  bool multi = false;
  double iou = -1, peer_iou = -1;
  double ms = 0, wall_ms = 0, peer_ms = 0;
  int exit_code = 0;
};

double iou(const cv::Mat& pred, const cv::Mat& truth, const cv::Mat& ignore) {
  cv::Mat p = pred >= 128, g = truth >= 128;
  cv::Mat keep = ignore.empty() ? cv::Mat(p.size(), CV_8U, cv::Scalar(255)) : (ignore < 128);
  const double inter = cv::countNonZero(p & g & keep), uni = cv::countNonZero((p | g) & keep);
  return uni > 0 ? inter / uni : 0.0;
}

int run(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::set<std::string> multi_subject(const fs::path& folder) {
  std::set<std::string> out;
  std::ifstream in(folder.parent_path() / "MANIFEST.tsv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("MULTI-SUBJECT") == std::string::npos) continue;
    const std::string file = line.substr(0, line.find('\t'));
    out.insert(fs::path(file).stem().string());
  }
  return out;
}

void summary(const char* title, const std::vector<Row>& rows, bool peer) {
  std::vector<double> a, b, ratio, per_mp;
  for (const Row& r : rows) {
    if (r.iou < 0) continue;
    a.push_back(r.iou);
    if (peer) {
      b.push_back(r.peer_iou);
      ratio.push_back(r.ms / r.peer_ms);
    }
    per_mp.push_back(r.ms / (r.size.area() / 1e6));
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / v.size();
  };
  std::printf("%-28s n=%-3zu mean IoU auto %.3f", title, a.size(), mean(a));
  if (peer) std::printf("  grabcut+gt-box %.3f  median time ratio %.3f", mean(b), median(ratio));
  std::printf("  median %.0f ms/MP\n", median(per_mp));
}

constexpr const char* kUsage =
    "usage: evaluate_extraction FOLDER [--cli PATH] [--no-peer] [--only SUBSTRING] [--keep DIR] "
    "[--config FILE]\n";

struct Args {
  std::string folder, only, keep;
  std::string cli = CHARANIM_CLI_PATH;
  std::string config;  // passed to `charanim extract --config`
  bool peer = true;
};

// The command line; exits with 0 for --help, 2 for a usage error.
Args parse_args(int argc, char** argv) {
  Args args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--cli" && i + 1 < argc) args.cli = argv[++i];
    else if (a == "--no-peer") args.peer = false;
    else if (a == "--only" && i + 1 < argc) args.only = argv[++i];
    else if (a == "--keep" && i + 1 < argc) args.keep = argv[++i];
    else if (a == "--config" && i + 1 < argc) args.config = argv[++i];
    else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else if (args.folder.empty()) args.folder = a;
    else {
      std::cerr << "evaluate_extraction: unexpected argument '" << a << "'\n";
      std::exit(2);
    }
  }
  if (args.folder.empty()) {
    std::cerr << kUsage;
    std::exit(2);
  }
  return args;
}

// The pictures of `folder` that have a mask, sorted.
std::vector<fs::path> pictures_with_masks(const fs::path& folder, const std::string& only) {
  std::vector<fs::path> images;
  for (const auto& e : fs::directory_iterator(folder)) {
    const fs::path p = e.path();
    const std::string ext = p.extension().string();
    if (ext != ".jpg" && ext != ".png") continue;
    const std::string stem = p.stem().string();
    if (stem.find('.') != std::string::npos) continue;  // NAME.mask.png, NAME.ignore.png, …
    if (!fs::exists(folder / (stem + ".mask.png"))) continue;
    if (!only.empty() && stem.find(only) == std::string::npos) continue;
    images.push_back(p);
  }
  std::sort(images.begin(), images.end());
  return images;
}

// Ground truth that does not fit its picture is a broken folder, not a score of 0: one line on
// stderr and exit 3.
void check_truth(const cv::Mat& bgr, const fs::path& img, const cv::Mat& m, const std::string& file,
                 const Args& args, const fs::path& scratch) {
  std::error_code ignored;
  if (bgr.empty()) {
    std::cerr << "evaluate_extraction: cannot read " << img << "\n";
    if (args.keep.empty()) fs::remove_all(scratch, ignored);
    std::exit(3);
  }
  if (m.empty() || m.size() != bgr.size()) {
    std::cerr << "evaluate_extraction: " << file
              << (m.empty() ? " cannot be read"
                            : cv::format(" is %dx%d but its picture is %dx%d", m.cols, m.rows,
                                         bgr.cols, bgr.rows))
              << "\n";
    if (args.keep.empty()) fs::remove_all(scratch, ignored);
    std::exit(3);
  }
}

// `charanim extract` on `img`: its IoU and the stage's time from the report into `r`.
void run_extract(const fs::path& img, const cv::Mat& truth, const cv::Mat& ignore,
                 const Args& args, const fs::path& scratch, Row& r) {
  const fs::path matte_path = scratch / (r.name + ".matte.png");
  const fs::path report_path = scratch / (r.name + ".json");
  std::error_code ec;
  fs::remove(matte_path, ec);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> cmd = {args.cli, "extract", img.string(), "-o", matte_path.string(),
                                  "--report", report_path.string(), "-q"};
  if (!args.config.empty()) cmd.insert(cmd.end(), {"--config", args.config});
  r.exit_code = run(cmd);
  r.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (r.exit_code == 0) {
    const cv::Mat matte = cv::imread(matte_path.string(), cv::IMREAD_GRAYSCALE);
    r.iou = iou(matte, truth, ignore);
    std::ifstream in(report_path);
    const nlohmann::json j = nlohmann::json::parse(in);
    r.ms = j["timings_ms"]["extract"].get<double>();
  } else {
    r.iou = 0;  // no matte counts as an empty one
    r.ms = r.wall_ms;
  }
}

// The peer: cv::grabCut from the true mask's bounding box, 5 iterations.
void run_peer(const cv::Mat& bgr, const cv::Mat& truth, const cv::Mat& ignore, Row& r) {
  std::vector<cv::Point> pts;
  cv::findNonZero(truth >= 128, pts);
  const cv::Rect box = cv::boundingRect(pts);
  cv::Mat mask(bgr.size(), CV_8U, cv::Scalar(cv::GC_BGD)), bgd, fgd;
  cv::theRNG().state = 1;
  const auto t1 = std::chrono::steady_clock::now();
  cv::grabCut(bgr, mask, box, bgd, fgd, 5, cv::GC_INIT_WITH_RECT);
  r.peer_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  const cv::Mat fg = (mask == cv::GC_FGD) | (mask == cv::GC_PR_FGD);
  r.peer_iou = iou(fg, truth, ignore);
}

Row evaluate(const fs::path& folder, const fs::path& img, const std::set<std::string>& multi,
             const Args& args, const fs::path& scratch) {
  Row r;
  r.name = img.stem().string();
  r.multi = multi.count(r.name) > 0;
  const cv::Mat truth = cv::imread((folder / (r.name + ".mask.png")).string(), cv::IMREAD_GRAYSCALE);
  const fs::path ignore_path = folder / (r.name + ".ignore.png");
  const cv::Mat ignore = fs::exists(ignore_path) ? cv::imread(ignore_path.string(), cv::IMREAD_GRAYSCALE) : cv::Mat();
  const cv::Mat bgr = cv::imread(img.string(), cv::IMREAD_COLOR);
  r.size = bgr.size();
  check_truth(bgr, img, truth, r.name + ".mask.png", args, scratch);
  if (fs::exists(ignore_path)) check_truth(bgr, img, ignore, r.name + ".ignore.png", args, scratch);
  run_extract(img, truth, ignore, args, scratch, r);
  if (args.peer) run_peer(bgr, truth, ignore, r);
  return r;
}

void print_row(const Row& r, bool peer) {
  std::printf("%-48s %4dx%-4d %6.3f %6s %8.0f %8s %7s%s%s\n", r.name.c_str(), r.size.width, r.size.height,
              r.iou, peer ? cv::format("%.3f", r.peer_iou).c_str() : "-", r.ms,
              peer ? cv::format("%.0f", r.peer_ms).c_str() : "-",
              peer ? cv::format("%.3f", r.ms / r.peer_ms).c_str() : "-", r.multi ? "  MULTI-SUBJECT" : "",
              r.exit_code ? cv::format("  (exit %d)", r.exit_code).c_str() : "");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  const Args args = parse_args(argc, argv);
  const fs::path folder = fs::absolute(args.folder);
  if (!fs::is_directory(folder)) {
    std::cerr << "evaluate_extraction: not a folder: " << folder << "\n";
    return 3;
  }
  if (!fs::exists(args.cli)) {
    std::cerr << "evaluate_extraction: charanim not found at " << args.cli << " (use --cli PATH)\n";
    return 3;
  }
  const fs::path scratch = args.keep.empty() ? fs::temp_directory_path() / ("evaluate_extraction." + std::to_string(getpid()))
                                             : fs::path(args.keep);
  fs::create_directories(scratch);
  const std::set<std::string> multi = multi_subject(folder);

  std::printf("%-48s %9s %6s %6s %8s %8s %7s\n", "image", "size", "auto", "peer", "auto_ms", "peer_ms", "ratio");
  std::vector<Row> rows;
  for (const fs::path& img : pictures_with_masks(folder, args.only)) {
    rows.push_back(evaluate(folder, img, multi, args, scratch));
    print_row(rows.back(), args.peer);
  }
  std::vector<Row> single, multis;
  for (const Row& r : rows) (r.multi ? multis : single).push_back(r);
  std::printf("\n");
  summary("all", rows, args.peer);
  if (!multis.empty()) {
    summary("single-subject", single, args.peer);
    summary("MULTI-SUBJECT", multis, args.peer);
  }
  if (args.keep.empty()) fs::remove_all(scratch);
  return 0;
}
