// evaluate_faces: the face metrics of METRICS.md "Faces", read on the rendered frames by dlib's
// HOG detector and 68-point shape predictor called here directly, independently of the
// pipeline's own face stage.
//
//   evaluate_faces PICTURE|FOLDER... [--cli PATH] [--face-model PATH] [--frames N] [--keep DIR]
//                  [-- EXTRA CHARANIM ARGS...]
//
// For each picture: `charanim animate PICTURE -o TMP/f.png --frames N --report TMP/r.json -q
// EXTRA…`, then frames 0, N/4 (half-way) and N/2 (key pose B) of the ping-pong are read:
// - face read: a face scoring ≥ 0 in the frame whose box overlaps frame 0's best face;
// - half-way landmark error: median over the 68 landmarks of |L(N/4) − (L0 + L(N/2))/2| / IOD,
//   IOD = the distance between the eyes' means (36–41, 42–47) in frame 0;
// - body still: in frame N/2, the window from 0.15 to 1.15 face heights (frame 0's box) below the
//   lower of the chins (landmark 8) of frames 0 and N/2, across frame 0's face box widened by
//   half its width each side: the fraction of pixels whose grey level differs from frame 0's by
//   more than 12;
// - from the report: the moving part (part.kind), the ghosting ratio quality.ghosting_mid /
//   quality.crossdissolve_ghosting_mid and the fold-over fraction.
// Prints a Markdown table, one row per picture and the aggregates (median, worst) over the
// pictures whose frame 0 has a face. Exit 0; 2 for bad arguments; 3 when the model cannot be read.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_processing/shape_predictor.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fs = std::filesystem;

namespace {

constexpr const char* kDefaultModel = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
constexpr int kDetectorMaxSide = 800;  // the detector's copy; one 2× retry when nothing is found
constexpr int kBodyGreyThreshold = 12;

struct ReadFace {
  cv::Rect2d box;
  std::array<cv::Point2d, 68> landmarks;
  double score = 0;
};

struct Reader {
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor predictor;
  double detect_ms = 0;  // total time in read_faces
  int calls = 0;
};

dlib::array2d<unsigned char> to_dlib(const cv::Mat& grey) {
  dlib::array2d<unsigned char> image(grey.rows, grey.cols);
  for (int r = 0; r < grey.rows; ++r)
    std::copy_n(grey.ptr<unsigned char>(r), grey.cols, &image[r][0]);
  return image;
}

std::vector<dlib::rect_detection> detect_scaled(Reader& reader, const cv::Mat& grey, double scale) {
  cv::Mat copy;
  cv::resize(grey, copy, cv::Size(), scale, scale, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  std::vector<dlib::rect_detection> found;
  reader.detector(to_dlib(copy), found, 0.0);
  for (dlib::rect_detection& d : found) {
    const dlib::rectangle& r = d.rect;
    d.rect = dlib::rectangle(std::lround(r.left() / scale), std::lround(r.top() / scale),
                             std::lround((r.right() + 1) / scale) - 1,
                             std::lround((r.bottom() + 1) / scale) - 1);
  }
  return found;
}

// The faces of a frame scoring ≥ 0, best first.
std::vector<ReadFace> read_faces(Reader& reader, const cv::Mat& bgr) {
  const auto start = std::chrono::steady_clock::now();
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const double scale = std::min(1.0, double(kDetectorMaxSide) / std::max(grey.cols, grey.rows));
  std::vector<dlib::rect_detection> found = detect_scaled(reader, grey, scale);
  if (found.empty()) found = detect_scaled(reader, grey, 2 * scale);
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) {
    return a.detection_confidence > b.detection_confidence;
  });
  const dlib::array2d<unsigned char> full = to_dlib(grey);
  std::vector<ReadFace> faces;
  for (const dlib::rect_detection& d : found) {
    const dlib::full_object_detection shape = reader.predictor(full, d.rect);
    ReadFace face;
    face.box = cv::Rect2d(d.rect.left(), d.rect.top(), d.rect.width(), d.rect.height());
    face.score = d.detection_confidence;
    for (int k = 0; k < 68; ++k)
      face.landmarks[k] = cv::Point2d(shape.part(k).x(), shape.part(k).y());
    faces.push_back(face);
  }
  reader.detect_ms +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ++reader.calls;
  return faces;
}

// The best face of `faces` whose box overlaps `reference`.
std::optional<ReadFace> overlapping(const std::vector<ReadFace>& faces,
                                    const cv::Rect2d& reference) {
  for (const ReadFace& f : faces) {
    if ((f.box & reference).area() > 0) return f;
  }
  return std::nullopt;
}

cv::Point2d mean_of(const ReadFace& f, int first, int last) {
  cv::Point2d s(0, 0);
  for (int k = first; k <= last; ++k) s += f.landmarks[k];
  return s / double(last - first + 1);
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double halfway_error(const ReadFace& f0, const ReadFace& f6, const ReadFace& f12) {
  const double iod = cv::norm(mean_of(f0, 42, 47) - mean_of(f0, 36, 41));
  std::vector<double> e;
  for (int k = 0; k < 68; ++k) {
    e.push_back(cv::norm(f6.landmarks[k] - 0.5 * (f0.landmarks[k] + f12.landmarks[k])) / iod);
  }
  return median(e);
}

double body_still(const cv::Mat& frame0, const cv::Mat& frame12, const ReadFace& f0,
                  const std::optional<ReadFace>& f12) {
  double chin = f0.landmarks[8].y;
  if (f12) chin = std::max(chin, f12->landmarks[8].y);
  const double h = f0.box.height, w = f0.box.width;
  const cv::Rect2d window(f0.box.x - 0.5 * w, chin + 0.15 * h, 2 * w, h);
  const cv::Rect r =
      cv::Rect(cv::Point(int(std::lround(window.x)), int(std::lround(window.y))),
               cv::Point(int(std::lround(window.br().x)), int(std::lround(window.br().y)))) &
      cv::Rect(0, 0, frame0.cols, frame0.rows);
  if (r.area() == 0) return NAN;
  cv::Mat g0, g12, diff;
  cv::cvtColor(frame0(r), g0, cv::COLOR_BGR2GRAY);
  cv::cvtColor(frame12(r), g12, cv::COLOR_BGR2GRAY);
  cv::absdiff(g0, g12, diff);
  return double(cv::countNonZero(diff > kBodyGreyThreshold)) / r.area();
}

int run(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, STDOUT_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct Row {
  std::string name;
  int exit_code = 0;
  bool read[3] = {false, false, false};
  double halfway = NAN, body = NAN, ghosting = NAN, foldover = NAN;
  std::string part = "?";
};

struct Settings {
  std::string cli = CHARANIM_CLI_PATH;
  std::string model = kDefaultModel;
  int frames = 24;
  std::string keep;
  std::vector<std::string> extra;
  std::vector<fs::path> pictures;
};

void read_report(const fs::path& path, Row& row) {
  std::ifstream in(path);
  if (!in) return;
  const nlohmann::json report = nlohmann::json::parse(in, nullptr, false);
  if (report.is_discarded()) return;
  if (report.contains("part") && report["part"].contains("kind")) row.part = report["part"]["kind"];
  if (report.contains("quality")) {
    const auto& q = report["quality"];
    if (q.contains("ghosting_mid") && q.contains("crossdissolve_ghosting_mid") &&
        q["crossdissolve_ghosting_mid"].get<double>() > 0) {
      row.ghosting =
          q["ghosting_mid"].get<double>() / q["crossdissolve_ghosting_mid"].get<double>();
    }
    if (q.contains("foldover_fraction")) row.foldover = q["foldover_fraction"];
  }
}

cv::Mat frame(const fs::path& dir, int index) {
  char name[32];
  std::snprintf(name, sizeof name, "f-%03d.png", index);
  return cv::imread((dir / name).string(), cv::IMREAD_COLOR);
}

Row evaluate(Reader& reader, const Settings& s, const fs::path& picture, const fs::path& dir) {
  Row row;
  row.name = picture.filename().string();
  std::vector<std::string> args = {s.cli,
                                   "animate",
                                   picture.string(),
                                   "-o",
                                   (dir / "f.png").string(),
                                   "--frames",
                                   std::to_string(s.frames),
                                   "--report",
                                   (dir / "r.json").string(),
                                   "-q"};
  args.insert(args.end(), s.extra.begin(), s.extra.end());
  row.exit_code = run(args);
  if (row.exit_code != 0) return row;
  read_report(dir / "r.json", row);
  const int index[3] = {0, s.frames / 4, s.frames / 2};
  cv::Mat frames[3];
  std::optional<ReadFace> faces[3];
  for (int i = 0; i < 3; ++i) {
    frames[i] = frame(dir, index[i]);
    if (frames[i].empty()) return row;
    const std::vector<ReadFace> found = read_faces(reader, frames[i]);
    faces[i] = i == 0 ? (found.empty() ? std::nullopt : std::optional(found.front()))
                      : overlapping(found, faces[0] ? faces[0]->box : cv::Rect2d());
    if (i == 0 && !faces[0]) return row;
    row.read[i] = faces[i].has_value();
  }
  if (faces[1] && faces[2]) row.halfway = halfway_error(*faces[0], *faces[1], *faces[2]);
  row.body = body_still(frames[0], frames[2], *faces[0], faces[2]);
  return row;
}

std::string fixed(double v, int digits = 3) {
  if (std::isnan(v)) return "–";
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

void print_table(const std::vector<Row>& rows, int frames) {
  const int half = frames / 4, b = frames / 2;
  std::printf(
      "| picture | face read 0/%d/%d | half-way error (IOD) | body still | moving part | ghosting "
      "ratio | fold-over |\n",
      half, b);
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    if (r.exit_code != 0) {
      std::printf("| %s | charanim exit %d | | | | | |\n", r.name.c_str(), r.exit_code);
      continue;
    }
    std::printf("| %s | %s/%s/%s | %s | %s | %s | %s | %s |\n", r.name.c_str(),
                r.read[0] ? "yes" : "no", r.read[1] ? "yes" : "no", r.read[2] ? "yes" : "no",
                fixed(r.halfway).c_str(), fixed(r.body).c_str(), r.part.c_str(),
                fixed(r.ghosting).c_str(), fixed(r.foldover, 4).c_str());
  }
}

void print_aggregate(const std::vector<Row>& rows, int frames) {
  std::vector<double> halfway, body, ghosting;
  int with_face = 0, read_half = 0, read_b = 0, head = 0;
  for (const Row& r : rows) {
    if (!r.read[0]) continue;
    ++with_face;
    read_half += r.read[1];
    read_b += r.read[2];
    head += r.part == "head";
    if (!std::isnan(r.halfway)) halfway.push_back(r.halfway);
    if (!std::isnan(r.body)) body.push_back(r.body);
    if (!std::isnan(r.ghosting)) ghosting.push_back(r.ghosting);
  }
  auto worst = [](const std::vector<double>& v) {
    return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
  };
  std::printf(
      "\n%zu pictures, %d with a face in frame 0: face read in frame %d on %d, in frame %d on %d; "
      "head moving on %d\n\n",
      rows.size(), with_face, frames / 4, read_half, frames / 2, read_b, head);
  std::printf("| aggregate (pictures with a face) | median | worst |\n|---|---|---|\n");
  std::printf("| half-way error (IOD), n=%zu | %s | %s |\n", halfway.size(),
              fixed(median(halfway)).c_str(), fixed(worst(halfway)).c_str());
  std::printf("| body still, n=%zu | %s | %s |\n", body.size(), fixed(median(body)).c_str(),
              fixed(worst(body)).c_str());
  std::printf("| ghosting ratio, n=%zu | %s | %s |\n", ghosting.size(),
              fixed(median(ghosting)).c_str(), fixed(worst(ghosting)).c_str());
}

bool is_picture(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
         ext == ".tiff" || ext == ".webp";
}

constexpr const char* kUsage =
    "usage: evaluate_faces PICTURE|FOLDER... [--cli PATH] [--face-model PATH] [--frames N] "
    "[--keep DIR] [-- EXTRA CHARANIM ARGS...]\n";

std::optional<Settings> parse(int argc, char** argv) {
  Settings s;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") {
      s.extra.assign(argv + i + 1, argv + argc);
      break;
    } else if (a == "--cli" && i + 1 < argc)
      s.cli = argv[++i];
    else if (a == "--face-model" && i + 1 < argc)
      s.model = argv[++i];
    else if (a == "--frames" && i + 1 < argc)
      s.frames = std::atoi(argv[++i]);
    else if (a == "--keep" && i + 1 < argc)
      s.keep = argv[++i];
    else if (a.starts_with("-"))
      return std::nullopt;
    else if (fs::is_directory(a)) {
      std::vector<fs::path> in_folder;
      for (const auto& e : fs::directory_iterator(a)) {
        if (e.is_regular_file() && is_picture(e.path())) in_folder.push_back(e.path());
      }
      std::sort(in_folder.begin(), in_folder.end());
      s.pictures.insert(s.pictures.end(), in_folder.begin(), in_folder.end());
    } else if (fs::is_regular_file(a))
      s.pictures.push_back(a);
    else {
      std::cerr << "evaluate_faces: no such picture or folder '" << a << "'\n";
      return std::nullopt;
    }
  }
  if (s.pictures.empty() || s.frames < 4) return std::nullopt;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  const std::optional<Settings> settings = parse(argc, argv);
  if (!settings) {
    std::cerr << kUsage;
    return 2;
  }
  Reader reader;
  const auto load_start = std::chrono::steady_clock::now();
  try {
    dlib::deserialize(settings->model) >> reader.predictor;
  } catch (const std::exception& e) {
    std::cerr << "evaluate_faces: cannot read face model '" << settings->model << "': " << e.what()
              << "\n";
    return 3;
  }
  const double load_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - load_start)
          .count();
  std::vector<Row> rows;
  for (const fs::path& picture : settings->pictures) {
    const fs::path dir = settings->keep.empty() ? fs::temp_directory_path() /
                                                      ("evaluate_faces." + std::to_string(getpid()))
                                                : fs::path(settings->keep) / picture.stem();
    fs::remove_all(dir);
    fs::create_directories(dir);
    rows.push_back(evaluate(reader, *settings, picture, dir));
    if (settings->keep.empty()) fs::remove_all(dir);
    std::fprintf(stderr, "evaluate_faces: %s done\n", picture.filename().string().c_str());
  }
  print_table(rows, settings->frames);
  print_aggregate(rows, settings->frames);
  std::printf(
      "\ndlib reader: model load %.0f ms, %.1f ms per frame read (detector + landmarks, %d "
      "frames)\n",
      load_ms, reader.calls ? reader.detect_ms / reader.calls : 0.0, reader.calls);
  return 0;
}
