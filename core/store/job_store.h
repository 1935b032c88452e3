// Training jobs as rows of the dataset store's database, so that they
// outlive the process that ran them: ids are never reused (the database
// assigns them), a job a crash interrupted is marked failed at the next
// start with its last recorded progress, and finished jobs stay queryable.
//
// The model service keeps live jobs in memory for its watchers and writes
// each state change (and progress, throttled) through this interface; the
// store is the record, the memory a cache. Options are stored as opaque JSON
// (style::OptionsToJson) so that this library stays below core/style.
//
// Written with a PostgreSQL implementation in mind (issue 10, scale-out):
// ids come from the database (SQLite AUTOINCREMENT, a PostgreSQL sequence);
// ClaimJob is a conditional update queued -> running naming the worker, so
// that two workers cannot both start one job. Replicas sharing one
// PostgreSQL would add a ClaimNextJob(owner) (UPDATE ... WHERE id = (SELECT
// id ... WHERE state = 'queued' ORDER BY id FOR UPDATE SKIP LOCKED LIMIT 1)
// RETURNING *) and sweep only jobs whose owner stopped renewing a lease;
// with SQLite one process owns the file, so FailInterruptedJobs at startup
// sweeps every unfinished job.
//
// Thread-safety: implementations are safe for concurrent use from many
// threads (the SQLite one shares its dataset store's connection and mutex).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace toonstyle::store {

enum class JobState { kQueued, kRunning, kSucceeded, kFailed, kCancelled };

// "queued", "running", "succeeded", "failed", "cancelled" (the stored text).
std::string_view JobStateName(JobState state);
bool IsTerminal(JobState state);

struct JobRecord {
  std::string id;            // "job-000042"; assigned by CreateJob
  std::string model;         // the model a success adds a version to
  std::string dataset;       // the training data
  std::string options_json;  // training options, opaque to the store
  JobState state = JobState::kQueued;
  std::string stage;         // "pooled", "per-character", ... (last reported)
  int iteration = 0;         // within the stage, last recorded
  int max_iter = 0;          // of the stage
  int total_iterations = 0;  // over all stages
  double objective = 0.0;    // last recorded objective
  std::string message;       // failure reason or summary
  int64_t version = 0;       // model version written, on success
  std::string owner;         // the worker that claimed it; "" while queued
  std::string created_at;    // UTC "YYYY-MM-DDTHH:MM:SS.sssZ", set by the store
  std::string updated_at;    // UTC, set by the store on every write
};

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Inserts `job` as queued (its id, owner and timestamps are ignored) and
  // returns the stored record with a fresh id, larger than every id this
  // database ever gave out. InvalidArgument for an empty model or dataset.
  virtual absl::StatusOr<JobRecord> CreateJob(const JobRecord& job) = 0;

  // queued -> running, owned by `owner`, only if the job is still queued:
  // true when this call claimed it, false when it was not queued (e.g.
  // cancelled meanwhile). NotFound for an unknown id.
  virtual absl::StatusOr<bool> ClaimJob(std::string_view id,
                                        std::string_view owner) = 0;

  // Writes state, stage, iteration, max_iter, total_iterations, objective,
  // message and version of `job.id` (the rest is kept). NotFound if absent.
  virtual absl::Status UpdateJob(const JobRecord& job) = 0;

  // NotFound (naming the id) for an unknown or malformed id.
  virtual absl::StatusOr<JobRecord> GetJob(std::string_view id) const = 0;

  // Every job, oldest (smallest id) first.
  virtual absl::StatusOr<std::vector<JobRecord>> ListJobs() const = 0;

  // Marks every queued or running job failed, keeping its last progress;
  // the message is `reason` plus where the job was. Returns the jobs it
  // changed (as they are now). Run once at startup, before new work.
  virtual absl::StatusOr<std::vector<JobRecord>> FailInterruptedJobs(
      std::string_view reason) = 0;
};

}  // namespace toonstyle::store
