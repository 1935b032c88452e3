// Background training jobs of the model service.
//
// A job is queued by Submit and run by one of a bounded set of worker
// threads, independent of any RPC: a client that disconnects while watching
// does not stop it. Progress (stage, iteration, objective) is published into
// the job's snapshot; watchers block in WaitForChange until the snapshot's
// sequence number moves past the one they saw.
//
// Every job is also a row of the job store (core/store/job_store.h, the
// dataset database): the store gives out the ids (never reused across
// restarts), and each state change is written through at once, progress at
// most every `progress_interval`, so that after a crash the row holds the
// last objective and iteration (ModelCore marks such rows failed at start).
// Jobs this process runs are kept in memory for the watchers; Get, List,
// Cancel and WaitForChange fall back to the store for older ones. A store
// write that fails is logged and the job goes on.
//
// Thread-safety: every public method is safe to call from any thread.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "core/factorization/nnsf_options.h"
#include "core/store/job_store.h"

namespace spdlog {
class logger;
}

namespace toonstyle::service {

using JobState = store::JobState;

struct JobSpec {
  std::string model;
  std::string dataset;
  nnsf::NnsfOptions options;
};

struct JobSnapshot {
  std::string id;
  JobSpec spec;
  JobState state = JobState::kQueued;
  std::string stage;
  int iteration = 0;     // within the current stage
  int max_iter = 0;      // of the current stage
  int total_iterations = 0;  // over all stages
  double objective = 0;  // latest objective reported
  std::optional<nnsf::IterationRecord> point;
  std::string message;   // failure reason or summary
  int64_t version = 0;   // model version written, on success
  std::string created_at;  // UTC, from the job store
  uint64_t sequence = 0; // bumps on every change
  bool terminal() const {
    return state == JobState::kSucceeded || state == JobState::kFailed ||
           state == JobState::kCancelled;
  }
};

// What a running job may report and check.
class JobControl {
 public:
  virtual ~JobControl() = default;
  virtual void Report(const std::string& stage, int max_iter,
                      const nnsf::IterationRecord& record) = 0;
  virtual bool cancelled() const = 0;
};

// Runs one job; returns the model version written or an error (CANCELLED
// when it stopped because control.cancelled()).
using JobRunner =
    std::function<absl::StatusOr<int64_t>(const JobSpec&, JobControl&)>;

struct TrainingJobsOptions {
  // Jobs run at once (worker threads); at least 1.
  int workers = 1;
  // Least time between two progress writes of one job to the store; state
  // and stage changes are written at once.
  std::chrono::milliseconds progress_interval{500};
  // Stored as each job's owner; empty = "<host>:<pid>:<start time>".
  std::string owner;
};

class TrainingJobs {
 public:
  // `store` must outlive this object; `logger` may be null.
  TrainingJobs(TrainingJobsOptions options, store::JobStore* store,
               JobRunner runner, std::shared_ptr<spdlog::logger> logger);
  ~TrainingJobs();  // cancels what runs, joins the workers
  TrainingJobs(const TrainingJobs&) = delete;
  TrainingJobs& operator=(const TrainingJobs&) = delete;

  // Records and queues a job; returns its snapshot (with the new id), or
  // the store's error (nothing queued then).
  absl::StatusOr<JobSnapshot> Submit(JobSpec spec);
  absl::StatusOr<JobSnapshot> Get(const std::string& id) const;
  // Every job in the store, oldest first (live ones as in memory).
  absl::StatusOr<std::vector<JobSnapshot>> List() const;
  // Requests cancellation; a queued job is cancelled at once.
  absl::StatusOr<JobSnapshot> Cancel(const std::string& id);
  // Blocks until the job's sequence exceeds `after` or `timeout` passes.
  absl::StatusOr<JobSnapshot> WaitForChange(const std::string& id,
                                            uint64_t after,
                                            std::chrono::milliseconds timeout) const;
  // Cancels every job and stops accepting work (used on SIGTERM).
  void Shutdown();

 private:
  struct Job;
  class Control;
  void WorkerLoop();
  // Writes the job's snapshot to the store unless that sequence is written.
  void Persist(const std::shared_ptr<Job>& job);

  const TrainingJobsOptions options_;
  store::JobStore* const store_;
  JobRunner runner_;
  std::shared_ptr<spdlog::logger> logger_;
  mutable std::mutex mu_;
  mutable std::condition_variable changed_;
  std::condition_variable work_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::vector<std::thread> workers_;
  bool stopping_ = false;
};

}  // namespace toonstyle::service
