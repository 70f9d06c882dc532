#pragma once
// The studio's jobs: an upload turned into an animation or an inspection, run by at most
// `workers` threads with a short queue behind them. Each job writes its files into a private
// temporary folder of its own (mode 0700), removed when the job ends; the folder of all jobs is
// removed when the queue stops. Progress comes from the library's Progress interface, so a job
// reports the CLI's stage names; a cancelled job stops at its next progress report.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "charanim/core/error.hpp"
#include "charanim/io/animation_writer.hpp"
#include "charanim/pipeline/animate.hpp"

namespace charanim::cli {

enum class JobKind { animate, inspect };
enum class JobState { queued, running, done, failed, cancelled };
// "queued", "running", "done", "failed" or "cancelled".
const char* state_name(JobState state);

// What a job is asked to do. No path in it comes from a client: the pictures are bytes.
struct JobSpec {
  JobKind kind = JobKind::animate;
  AnimateOptions options;
  OutputFormat format = OutputFormat::gif;
  std::string image;         // the uploaded picture
  std::string image_name;    // the name messages give it (the upload's file name, made safe)
  std::string image_suffix;  // the temporary file's extension (".jpg"; "" when unknown)
  std::string second;        // a second pose's bytes; empty = none
  std::string second_name;
  std::string second_suffix;
};

// An HTTP answer: status, Content-Type and body.
struct JobOutcome {
  int status = 500;
  std::string content_type = "application/json";
  std::string body;
};

struct JobStatus {
  JobState state = JobState::queued;
  std::string stage;  // the running stage's name ("extract", "render", ...); "" before the first
  int done = 0;       // steps of the stage finished
  int total = 0;      // steps of the stage (0 = unknown)
};

class Job {
 public:
  Job(std::string id, JobSpec spec) : id_(std::move(id)), spec_(std::move(spec)) {}
  const std::string& id() const { return id_; }
  JobStatus status() const;
  // Asks the job to stop; a queued job ends at once, a running one at its next progress report.
  void cancel();
  bool cancel_requested() const;
  // Blocks until the job has ended; then its outcome.
  JobOutcome wait();
  bool ended() const;
  // The outcome of an ended job (409 while it has not ended).
  JobOutcome outcome() const;

 private:
  friend class JobQueue;
  friend class JobProgress;
  void start();
  void set_stage(std::string_view name, int total);
  void set_done(int done);
  void finish(JobState state, JobOutcome outcome);

  const std::string id_;
  JobSpec spec_;
  mutable std::mutex mutex_;
  std::condition_variable ended_cv_;
  JobStatus status_;
  JobOutcome outcome_;
  bool cancel_ = false;
};

class JobQueue {
 public:
  // `workers` jobs run at once, `queue_limit` more wait; files live under a fresh private folder
  // in the system's temporary folder.
  JobQueue(int workers, int queue_limit);
  ~JobQueue();
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  // The new job, or nullptr when the queue is full or stopping.
  std::shared_ptr<Job> submit(JobSpec spec);
  std::shared_ptr<Job> find(const std::string& id) const;
  // Cancels the job and forgets it; false when there is no such job.
  bool remove(const std::string& id);
  // Cancels every job and refuses new ones (callable from any thread).
  void cancel_all();
  // cancel_all(), then waits for the workers and removes the folder of all jobs.
  void stop();
  const std::filesystem::path& folder() const { return root_; }

 private:
  void work();
  void run(Job& job);
  void forget_old_jobs();

  std::filesystem::path root_;
  std::size_t queue_limit_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Job>> waiting_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::vector<std::string> finished_order_;
  std::vector<std::thread> workers_;
  bool stopping_ = false;
  std::uint64_t counter_ = 0;
};

// The HTTP status of a library error: bad options 400, a picture charanim cannot read 415,
// nothing to animate 422, anything else 500.
int http_status(ErrorCode code);

// The outcome of a failed job: `status` and {"error": message}.
JobOutcome error_outcome(int status, const std::string& message);

}  // namespace charanim::cli
