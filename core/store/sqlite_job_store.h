// SQLite implementation of JobStore, on the dataset store's connection
// (internal to core/store: OpenSqliteDatasetStore creates it and hands it
// out as DatasetStore::jobs()).
//
// Schema (dataset schema version 2): jobs(id INTEGER PRIMARY KEY
// AUTOINCREMENT, model, dataset, options, state, stage, iteration, max_iter,
// total_iterations, objective, message, version, owner, created_at,
// updated_at). AUTOINCREMENT never hands out an id twice, even after rows
// are deleted; the text id is "job-" plus the row id, zero-padded to six.
//
// Thread-safety: every method locks `mu`, the mutex that serializes the
// shared connection.
#pragma once

#include <sqlite3.h>

#include <mutex>

#include "core/store/job_store.h"

namespace toonstyle::store {

// The jobs table, created by the migration to dataset schema version 2.
extern const char* const kSqliteJobsSchema;

class SqliteJobStore final : public JobStore {
 public:
  SqliteJobStore(sqlite3* db, std::mutex* mu) : db_(db), mu_(mu) {}

  absl::StatusOr<JobRecord> CreateJob(const JobRecord& job) override;
  absl::StatusOr<bool> ClaimJob(std::string_view id,
                                std::string_view owner) override;
  absl::Status UpdateJob(const JobRecord& job) override;
  absl::StatusOr<JobRecord> GetJob(std::string_view id) const override;
  absl::StatusOr<std::vector<JobRecord>> ListJobs() const override;
  absl::StatusOr<std::vector<JobRecord>> FailInterruptedJobs(
      std::string_view reason) override;

 private:
  absl::StatusOr<JobRecord> GetLocked(int64_t row) const;

  sqlite3* db_;     // not owned
  std::mutex* mu_;  // not owned; serializes db_
};

}  // namespace toonstyle::store
