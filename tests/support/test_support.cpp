#include "support/test_support.hpp"

#include "support/bad_inputs.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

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

namespace {
std::optional<fs::path> built(const fs::path& p) {
  std::error_code ec;
  if (fs::exists(p, ec)) return p;
  return std::nullopt;
}
}  // namespace

std::optional<fs::path> example_picture() { return built(CHARANIM_EXAMPLE_PICTURE); }

std::optional<fs::path> wizard_picture() { return built(CHARANIM_WIZARD_PICTURE); }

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

Matte matte_of(const cv::Mat& alpha) {
  Matte m;
  m.alpha = alpha.clone();
  m.box = cv::boundingRect(alpha >= 128);
  m.source = "test";
  return m;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

CliProcess::CliProcess(const std::vector<std::string>& args, const CliOptions& options)
    : options_(options) {
  // Everything the child needs is prepared here: between fork and exec only async-signal-safe
  // calls are allowed (the test process has threads).
  const std::string out = (capture_ / "stdout").string(), err = (capture_ / "stderr").string();
  std::vector<std::string> argv_strings = {CHARANIM_CLI_PATH};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    const std::string name = entry.substr(0, entry.find('='));
    const bool replaced = std::any_of(options.env.begin(), options.env.end(), [&](const std::string& o) {
      return o.substr(0, o.find('=')) == name;
    });
    if (!replaced) env_strings.push_back(entry);
  }
  env_strings.insert(env_strings.end(), options.env.begin(), options.env.end());
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  const long long fsize = options.file_size_limit;

  started_ = now_s();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int in_fd = ::open("/dev/null", O_RDONLY);
    const int out_fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in_fd < 0 || out_fd < 0 || err_fd < 0) ::_exit(127);
    ::dup2(in_fd, STDIN_FILENO);
    ::dup2(out_fd, STDOUT_FILENO);
    ::dup2(err_fd, STDERR_FILENO);
    if (fsize >= 0) {
      const struct rlimit limit = {static_cast<rlim_t>(fsize), static_cast<rlim_t>(fsize)};
      ::setrlimit(RLIMIT_FSIZE, &limit);
      ::signal(SIGXFSZ, SIG_IGN);  // writes past the limit fail with EFBIG, as on a full disk
    }
    ::execve(argv[0], argv.data(), envp.data());
    ::_exit(127);
  }
  pid_ = pid;
}

CliProcess::~CliProcess() {
  if (pid_ > 0 && !reaped_) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status_, 0);
  }
}

bool CliProcess::running() {
  if (reaped_) return false;
  if (::waitpid(pid_, &status_, WNOHANG) == pid_) reaped_ = true;
  return !reaped_;
}

void CliProcess::send_signal(int signal) {
  if (!reaped_) ::kill(pid_, signal);
}

CliResult CliProcess::wait() {
  CliResult result;
  while (running()) {
    if (options_.timeout_s > 0 && now_s() - started_ > options_.timeout_s) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status_, 0);
      reaped_ = true;
      result.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  result.seconds = now_s() - started_;
  result.exit_code = WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  result.out = slurp(capture_ / "stdout");
  result.err = slurp(capture_ / "stderr");
  return result;
}

CliResult run_cli(const std::vector<std::string>& args, const CliOptions& options) {
  CliProcess process(args, options);
  return process.wait();
}

CliResult run_cli(const std::vector<std::string>& args) { return run_cli(args, CliOptions{}); }

SyntheticCharacter make_synthetic_character(cv::Size size) {
  SyntheticCharacter c;
  draw_character(size, c.bgr, c.mask);
  return c;
}

int count_lines(const std::string& text) {
  if (text.empty()) return 0;
  int n = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  if (text.back() != '\n') ++n;
  return n;
}

}  // namespace charanim::test
