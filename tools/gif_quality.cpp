// gif_quality: how good and how small charanim's GIFs are (issue "Output formats", METRICS.md
// style). For every picture in a folder (default ../shared/data/portraits):
//   1. animate it once to OUT.gif with a sprite sheet beside it: the sheet holds the rendered
//      frames exactly (lossless PNG), so the GIF and the reference come from the same run;
//   2. decode the GIF as a player does (sub-rectangles, transparency, disposal) and compute the
//      PSNR of every frame against the rendered frame (RGB, peak 255), then the mean over frames;
//   3. make FFmpeg's two-pass GIF of the same frames (palettegen, then paletteuse, FFmpeg's
//      defaults: one global palette, sierra2_4a dithering) and compare file sizes.
// Prints one line per picture and the means; --json FILE writes the figures.
// Acceptance: mean PSNR ≥ 30 dB and size ≤ 1.2 × FFmpeg's.
//
//   gif_quality [--data DIR] [--frames N] [--fps F] [--json FILE] [--keep DIR]

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/pipeline/animate.hpp"
#include "unit/io/gif_test_support.hpp"

namespace fs = std::filesystem;
using namespace charanim;

namespace {

double psnr_rgb(const std::vector<std::uint8_t>& rgb, const cv::Mat& bgr) {
  cv::Mat decoded(bgr.rows, bgr.cols, CV_8UC3, const_cast<std::uint8_t*>(rgb.data()));
  cv::Mat decoded_bgr;
  cv::cvtColor(decoded, decoded_bgr, cv::COLOR_RGB2BGR);
  return cv::PSNR(decoded_bgr, bgr, 255.0);
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string quote(const fs::path& p) { return "'" + p.string() + "'"; }

}  // namespace

int main(int argc, char** argv) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  fs::path data = fs::path(CHARANIM_SHARED_DATA) / "portraits";
  fs::path json_out, keep;
  AnimateOptions options;
  options.schedule.frames = 24;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--data") data = v;
    else if (a == "--frames") options.schedule.frames = std::stoi(v);
    else if (a == "--fps") options.schedule.fps = std::stod(v);
    else if (a == "--json") json_out = v;
    else if (a == "--keep") keep = v;
    else {
      std::cerr << "gif_quality: unknown option " << a << "\n";
      return 2;
    }
  }
  std::vector<fs::path> pictures;
  for (const auto& e : fs::directory_iterator(data)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") pictures.push_back(e.path());
  }
  std::sort(pictures.begin(), pictures.end());
  if (pictures.empty()) {
    std::cerr << "gif_quality: no pictures in " << data << "\n";
    return 3;
  }
  const fs::path scratch = keep.empty() ? fs::temp_directory_path() / ("gif_quality." + std::to_string(::getpid())) : keep;
  fs::create_directories(scratch);

  nlohmann::ordered_json results = nlohmann::ordered_json::array();
  double sum_psnr = 0, sum_ratio = 0, sum_ffmpeg_psnr = 0, worst_psnr = 1e9, worst_ratio = 0;
  int n = 0;
  std::printf("%-40s %10s %10s %10s %10s %7s\n", "picture", "psnr_dB", "ffmpeg_dB", "bytes",
              "ffmpeg_B", "ratio");
  for (const fs::path& picture : pictures) {
    const fs::path dir = scratch / picture.stem();
    fs::create_directories(dir);
    const fs::path gif = dir / "charanim.gif", sheet = dir / "frames.png";
    AnimateOptions o = options;
    o.writer.sprite_sheet = sheet.string();
    NullProgress quiet;
    try {
      animate_file(picture, gif, o, quiet);
    } catch (const Error& e) {
      std::printf("%-40s skipped: %s\n", picture.filename().c_str(), e.what());
      continue;
    }
    // The rendered frames, cut from the sheet, also written for FFmpeg.
    const cv::Mat grid = cv::imread(sheet.string(), cv::IMREAD_COLOR);
    const nlohmann::json layout = nlohmann::json::parse(std::ifstream(dir / "frames.json"));
    std::vector<cv::Mat> frames;
    for (std::size_t i = 0; i < layout["frames"].size(); ++i) {
      const auto& r = layout["frames"][i];
      frames.push_back(grid(cv::Rect(r["x"], r["y"], r["w"], r["h"])).clone());
      char name[32];
      std::snprintf(name, sizeof name, "f-%03zu.png", i);
      cv::imwrite((dir / name).string(), frames.back());
    }
    const std::string fps = std::to_string(o.schedule.effective_fps());
    const fs::path palette = dir / "palette.png", peer = dir / "ffmpeg.gif";
    if (run("ffmpeg -v error -y -framerate " + fps + " -i " + quote(dir / "f-%03d.png") +
            " -vf palettegen " + quote(palette)) != 0 ||
        run("ffmpeg -v error -y -framerate " + fps + " -i " + quote(dir / "f-%03d.png") + " -i " +
            quote(palette) + " -lavfi paletteuse " + quote(peer)) != 0) {
      std::cerr << "gif_quality: ffmpeg failed on " << picture << "\n";
      return 1;
    }
    const test::DecodedGif ours = test::decode_gif(gif), theirs = test::decode_gif(peer);
    if (!ours.ok || ours.frames != static_cast<int>(frames.size()) || !theirs.ok ||
        theirs.frames != ours.frames) {
      std::cerr << "gif_quality: cannot decode the GIFs of " << picture << "\n";
      return 1;
    }
    double psnr = 0, peer_psnr = 0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      psnr += psnr_rgb(ours.rgb[i], frames[i]);
      peer_psnr += psnr_rgb(theirs.rgb[i], frames[i]);
    }
    psnr /= frames.size();
    peer_psnr /= frames.size();
    const auto bytes = fs::file_size(gif), peer_bytes = fs::file_size(peer);
    const double ratio = static_cast<double>(bytes) / peer_bytes;
    std::printf("%-40s %10.2f %10.2f %10ju %10ju %7.3f\n", picture.filename().c_str(), psnr,
                peer_psnr, static_cast<std::uintmax_t>(bytes), static_cast<std::uintmax_t>(peer_bytes),
                ratio);
    std::fflush(stdout);
    results.push_back({{"picture", picture.filename().string()}, {"frames", frames.size()},
                       {"psnr_db", psnr}, {"ffmpeg_psnr_db", peer_psnr}, {"bytes", bytes},
                       {"ffmpeg_bytes", peer_bytes}, {"size_ratio", ratio}});
    sum_psnr += psnr;
    sum_ffmpeg_psnr += peer_psnr;
    sum_ratio += ratio;
    worst_psnr = std::min(worst_psnr, psnr);
    worst_ratio = std::max(worst_ratio, ratio);
    ++n;
    if (keep.empty()) fs::remove_all(dir);
  }
  if (keep.empty()) fs::remove_all(scratch);
  if (n == 0) return 3;
  std::printf("mean psnr %.2f dB (ffmpeg %.2f dB, worst %.2f dB), mean size ratio %.3f (worst %.3f), %d pictures\n",
              sum_psnr / n, sum_ffmpeg_psnr / n, worst_psnr, sum_ratio / n, worst_ratio, n);
  if (!json_out.empty()) {
    nlohmann::ordered_json all = {{"pictures", results},
                                  {"mean_psnr_db", sum_psnr / n},
                                  {"mean_ffmpeg_psnr_db", sum_ffmpeg_psnr / n},
                                  {"worst_psnr_db", worst_psnr},
                                  {"mean_size_ratio", sum_ratio / n},
                                  {"worst_size_ratio", worst_ratio}};
    std::ofstream(json_out) << all.dump(2) << "\n";
  }
  return 0;
}
