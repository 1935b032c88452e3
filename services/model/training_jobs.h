// Background training jobs of the model service.
//
// A job is queued by Submit and run by one of a bounded set of worker
// threads, independent of any RPC: a client that disconnects while watching
// does not stop it. Progress (stage, iteration, objective) is published into
// the job's snapshot; watchers block in WaitForChange until the snapshot's
// sequence number moves past the one they saw. Jobs live in memory (the
// models they produce are persisted by the runner).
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

namespace toonstyle::service {

enum class JobState { kQueued, kRunning, kSucceeded, kFailed, kCancelled };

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

class TrainingJobs {
 public:
  TrainingJobs(int workers, JobRunner runner);
  ~TrainingJobs();  // cancels what runs, joins the workers
  TrainingJobs(const TrainingJobs&) = delete;
  TrainingJobs& operator=(const TrainingJobs&) = delete;

  // Queues a job; returns its snapshot (with the new id).
  JobSnapshot Submit(JobSpec spec);
  absl::StatusOr<JobSnapshot> Get(const std::string& id) const;
  std::vector<JobSnapshot> List() const;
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

  JobRunner runner_;
  mutable std::mutex mu_;
  mutable std::condition_variable changed_;
  std::condition_variable work_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::vector<std::thread> workers_;
  bool stopping_ = false;
  uint64_t next_id_ = 1;
};

}  // namespace toonstyle::service
