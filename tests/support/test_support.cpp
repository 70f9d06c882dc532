#include "support/test_support.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>

#include <opencv2/imgproc.hpp>

extern char** environ;

namespace charanim::test {
namespace fs = std::filesystem;

std::optional<fs::path> shared_data() {
  const fs::path p = CHARANIM_SHARED_DATA;
  std::error_code ec;
  if (fs::is_directory(p / "portraits", ec)) return fs::weakly_canonical(p);
  return std::nullopt;
}

std::optional<fs::path> example_picture() {
  const fs::path p = CHARANIM_EXAMPLE_PICTURE;
  std::error_code ec;
  if (fs::exists(p, ec)) return p;
  return std::nullopt;
}

ScratchDir::ScratchDir() {
  std::string pattern = (fs::temp_directory_path() / "charanim-test-XXXXXX").string();
  char* made = ::mkdtemp(pattern.data());
  if (!made) throw std::runtime_error("mkdtemp failed");
  path_ = made;
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::vector<std::string> ScratchDir::files() const {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

CliResult run_cli(const std::vector<std::string>& args) {
  ScratchDir dir;
  const fs::path out = dir / "stdout", err = dir / "stderr";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> argv_strings = {CHARANIM_CLI_PATH};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  CliResult result;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) {
    posix_spawn_file_actions_destroy(&actions);
    result.err = "spawn failed";
    return result;
  }
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = slurp(out);
  result.err = slurp(err);
  return result;
}

SyntheticCharacter make_synthetic_character(cv::Size size) {
  SyntheticCharacter c;
  c.bgr.create(size, CV_8UC3);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> noise(-18, 18);
  // Background: a soft green-to-grey gradient with texture.
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const int g = 120 + 60 * x / size.width;
      c.bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(90 + noise(rng)),
                                             cv::saturate_cast<uchar>(g + noise(rng)),
                                             cv::saturate_cast<uchar>(100 + noise(rng)));
    }
  }
  c.mask = cv::Mat::zeros(size, CV_8UC1);
  const cv::Point centre(size.width / 2, size.height / 2);
  const int u = std::min(size.width, size.height) / 14;
  // Body, head, a raised arm and a nose pointing left (asymmetric).
  cv::ellipse(c.mask, centre + cv::Point(0, 2 * u), cv::Size(2 * u, 3 * u), 0, 0, 360, 255, cv::FILLED);
  cv::circle(c.mask, centre + cv::Point(0, -2 * u), static_cast<int>(1.6 * u), 255, cv::FILLED);
  cv::ellipse(c.mask, centre + cv::Point(2 * u, 0), cv::Size(u / 2, 2 * u), -35, 0, 360, 255, cv::FILLED);
  cv::ellipse(c.mask, centre + cv::Point(-2 * u, -2 * u), cv::Size(u, u / 3), 0, 0, 360, 255, cv::FILLED);
  cv::Mat character(size, CV_8UC3, cv::Scalar(40, 40, 200));  // red
  cv::circle(character, centre + cv::Point(0, -2 * u), static_cast<int>(1.6 * u), cv::Scalar(140, 200, 250), cv::FILLED);
  cv::circle(character, centre + cv::Point(-u / 2, -2 * u - u / 3), u / 4, cv::Scalar(30, 30, 30), cv::FILLED);
  character.copyTo(c.bgr, c.mask);
  return c;
}

int count_lines(const std::string& text) {
  if (text.empty()) return 0;
  int n = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  if (text.back() != '\n') ++n;
  return n;
}

}  // namespace charanim::test
