#include "studio_jobs.hpp"

#include <stdlib.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "charanim/core/error.hpp"
#include "charanim/pipeline/prepare.hpp"
#include "studio_inspect.hpp"

namespace charanim::cli {
namespace fs = std::filesystem;

namespace {

// Finished jobs kept for GET /api/jobs/{id}/result before the oldest is forgotten.
constexpr std::size_t kKeptFinished = 16;

// Thrown by a job's progress when it was cancelled; no std::exception, so that nothing in the
// pipeline takes it for an error of its own.
struct Cancelled {};

// A fresh folder `parent`/PREFIX-XXXXXX that only this user can enter.
fs::path make_private_folder(const fs::path& parent, const std::string& prefix) {
  std::string pattern = (parent / (prefix + "-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw Error(ErrorCode::internal,
                "cannot make a temporary folder under '" + parent.string() + "'");
  }
  return pattern;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw Error(ErrorCode::internal, "cannot write a job's file");
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  if (from.empty()) return s;
  for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) {
    s.replace(p, from.size(), to);
  }
  return s;
}

std::string content_type_of(OutputFormat format) {
  switch (format) {
    case OutputFormat::gif:
      return "image/gif";
    case OutputFormat::webp:
      return "image/webp";
    case OutputFormat::mp4:
      return "video/mp4";
    case OutputFormat::png:
      return "image/png";
    case OutputFormat::null:
      break;
  }
  return "application/octet-stream";
}

// One line, as the CLI prints it: the message names the upload, not the job's folder; a message
// naming no file is about the picture and is prefixed with its name (as the CLI does).
std::string client_message(const std::string& what, const fs::path& input, const fs::path& second,
                           const JobSpec& spec) {
  std::string m = what;
  std::replace(m.begin(), m.end(), '\n', ' ');
  const bool named = m.find(input.string()) != std::string::npos ||
                     (!second.empty() && m.find(second.string()) != std::string::npos);
  m = replace_all(m, input.string(), spec.image_name);
  if (!second.empty()) m = replace_all(m, second.string(), spec.second_name);
  return named ? m : spec.image_name + ": " + m;
}

// An animate job: the CLI's pipeline, writing into the job's folder.
JobOutcome run_animate_job(const JobSpec& spec, AnimateOptions options, const fs::path& input,
                           const fs::path& folder, Progress& progress) {
  const fs::path output = folder / ("output" + extension_of(spec.format));
  options.format = spec.format;
  animate_file(input, output, options, progress);
  return {200, content_type_of(spec.format), read_bytes(output)};
}

JobOutcome run_inspect_job(const AnimateOptions& options, const fs::path& input,
                           const fs::path& folder, Progress& progress) {
  AnimateReport report;
  const Preparation prep = prepare_poses(input, folder / "inspect", options, progress, report);
  return {200, "application/json", inspect_json(prep)};
}

}  // namespace

// The HTTP status of a library error: bad options 400, a picture charanim cannot read 415,
// nothing to animate 422, anything else 500.
int http_status(ErrorCode code) {
  switch (code) {
    case ErrorCode::usage:
      return 400;
    case ErrorCode::input:
      return 415;
    case ErrorCode::nothing_to_animate:
      return 422;
    case ErrorCode::internal:
      break;
  }
  return 500;
}

const char* state_name(JobState state) {
  switch (state) {
    case JobState::queued:
      return "queued";
    case JobState::running:
      return "running";
    case JobState::done:
      return "done";
    case JobState::failed:
      return "failed";
    case JobState::cancelled:
      break;
  }
  return "cancelled";
}

JobOutcome error_outcome(int status, const std::string& message) {
  return {status, "application/json", nlohmann::json{{"error", message}}.dump()};
}

// A job's view of the library's progress: the stage and its steps, and the place where a
// cancelled job stops.
class JobProgress final : public Progress {
 public:
  explicit JobProgress(Job& job) : job_(job) {}
  void begin_stage(std::string_view name, int total) override {
    if (job_.cancel_requested()) throw Cancelled{};
    job_.set_stage(name, total);
  }
  void step(int done) override {
    if (job_.cancel_requested()) throw Cancelled{};
    job_.set_done(done);
  }
  void end_stage() override {}  // called while unwinding too: must not throw

 private:
  Job& job_;
};

JobStatus Job::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

void Job::cancel() {
  std::lock_guard<std::mutex> lock(mutex_);
  cancel_ = true;
}

bool Job::cancel_requested() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return cancel_;
}

bool Job::ended() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_.state != JobState::queued && status_.state != JobState::running;
}

JobOutcome Job::wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  ended_cv_.wait(lock, [this] {
    return status_.state != JobState::queued && status_.state != JobState::running;
  });
  return outcome_;
}

JobOutcome Job::outcome() const {
  if (!ended()) return error_outcome(409, "the job has not finished");
  std::lock_guard<std::mutex> lock(mutex_);
  return outcome_;
}

void Job::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  status_.state = JobState::running;
}

void Job::set_stage(std::string_view name, int total) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_.stage = name;
  status_.total = total;
  status_.done = 0;
}

void Job::set_done(int done) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_.done = done;
}

void Job::finish(JobState state, JobOutcome outcome) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.state = state;
    outcome_ = std::move(outcome);
    spec_.image.clear();
    spec_.image.shrink_to_fit();
    spec_.second.clear();
    spec_.second.shrink_to_fit();
  }
  ended_cv_.notify_all();
}

JobQueue::JobQueue(int workers, int queue_limit)
    : root_(make_private_folder(fs::temp_directory_path(), "charanim-studio")),
      queue_limit_(static_cast<std::size_t>(std::max(0, queue_limit))) {
  // OpenCV builds its BGR → Lab tables on first use without a lock: built once, before the
  // workers start.
  cv::Mat lab;
  cv::cvtColor(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(0)), lab, cv::COLOR_BGR2Lab);
  for (int i = 0; i < std::max(1, workers); ++i) workers_.emplace_back([this] { work(); });
}

JobQueue::~JobQueue() { stop(); }

std::shared_ptr<Job> JobQueue::submit(JobSpec spec) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_ || waiting_.size() >= queue_limit_ + workers_.size()) return nullptr;
  std::size_t running = 0;
  for (const auto& [id, job] : jobs_) running += job->status().state == JobState::running;
  if (waiting_.size() + running >= queue_limit_ + workers_.size()) return nullptr;
  static std::mt19937_64 random{std::random_device{}()};
  char id[40];
  std::snprintf(id, sizeof id, "%016llx%04llx", static_cast<unsigned long long>(random()),
                static_cast<unsigned long long>(++counter_ & 0xffff));
  auto job = std::make_shared<Job>(id, std::move(spec));
  jobs_.emplace(job->id(), job);
  waiting_.push_back(job);
  wake_.notify_one();
  return job;
}

std::shared_ptr<Job> JobQueue::find(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = jobs_.find(id);
  return it == jobs_.end() ? nullptr : it->second;
}

bool JobQueue::remove(const std::string& id) {
  std::shared_ptr<Job> job;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return false;
    job = it->second;
    jobs_.erase(it);
    finished_order_.erase(std::remove(finished_order_.begin(), finished_order_.end(), id),
                          finished_order_.end());
  }
  job->cancel();
  return true;
}

void JobQueue::cancel_all() {
  std::lock_guard<std::mutex> lock(mutex_);
  stopping_ = true;
  for (auto& [id, job] : jobs_) job->cancel();
  wake_.notify_all();
}

void JobQueue::stop() {
  cancel_all();
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
  std::error_code ec;
  fs::remove_all(root_, ec);
}

void JobQueue::work() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !waiting_.empty(); });
      if (waiting_.empty()) return;
      job = waiting_.front();
      waiting_.pop_front();
      job->start();
    }
    run(*job);
    std::lock_guard<std::mutex> lock(mutex_);
    if (jobs_.count(job->id())) finished_order_.push_back(job->id());
    forget_old_jobs();
  }
}

// Runs one job in a folder of its own, removed before the job is said to have ended.
void JobQueue::run(Job& job) {
  const JobSpec& spec = job.spec_;
  JobState state = JobState::done;
  JobOutcome outcome;
  fs::path folder, input, second;
  try {
    if (job.cancel_requested()) throw Cancelled{};
    folder = make_private_folder(root_, "job");
    input = folder / ("input" + spec.image_suffix);
    write_bytes(input, spec.image);
    AnimateOptions options = spec.options;  // with the second pose's file in the folder
    if (!spec.second.empty()) {
      second = folder / ("second" + spec.second_suffix);
      write_bytes(second, spec.second);
      options.second_pose = second;
    }
    JobProgress progress(job);
    outcome = spec.kind == JobKind::animate
                  ? run_animate_job(spec, std::move(options), input, folder, progress)
                  : run_inspect_job(options, input, folder, progress);
  } catch (const Cancelled&) {
    state = JobState::cancelled;
    outcome = error_outcome(409, "cancelled");
  } catch (const Error& e) {
    state = JobState::failed;
    outcome = error_outcome(http_status(e.code()), client_message(e.what(), input, second, spec));
  } catch (const cv::Exception& e) {
    state = JobState::failed;
    outcome = error_outcome(500, "internal error (OpenCV): " + std::string(e.what()));
  } catch (const std::exception& e) {
    state = JobState::failed;
    outcome = error_outcome(500, "internal error: " + std::string(e.what()));
  }
  std::error_code ec;
  if (!folder.empty()) fs::remove_all(folder, ec);
  job.finish(state, std::move(outcome));
}

void JobQueue::forget_old_jobs() {
  while (finished_order_.size() > kKeptFinished) {
    jobs_.erase(finished_order_.front());
    finished_order_.erase(finished_order_.begin());
  }
}

}  // namespace charanim::cli
