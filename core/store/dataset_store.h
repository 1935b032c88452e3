// Datasets of labelled skeleton sequences (the training input of NNSF: each
// sequence is one character performing one motion class, nnsf.md section 2:
// X_c stacks a character's frames, Y one-hots their motion classes).
//
// DatasetStore is the abstract seam; OpenSqliteDatasetStore is the one
// implementation today (PostgreSQL can follow behind the same interface).
// The same database holds the training jobs (jobs(), job_store.h).
// Sequences get ids increasing in insertion order; LoadSequences returns
// them in that order with every SkeletonSequence field as it was added,
// NaN points included.
//
// Thread-safety: every implementation must be safe for concurrent use of
// one instance from many threads. The SQLite one serializes calls on one
// connection behind a mutex; other processes may share the file (WAL mode,
// busy timeout).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"
#include "core/store/job_store.h"

namespace toonstyle::store {

struct DatasetInfo {
  std::string name;
  int num_sequences = 0;
  int64_t num_frames = 0;               // summed over sequences
  std::vector<std::string> characters;  // sorted, unique
  std::vector<std::string> motion_classes;  // sorted, unique
};

struct SequenceSummary {
  int64_t id = 0;
  std::string character, motion_class;
  int num_frames = 0;
  double fps = 0.0;
};

class DatasetStore {
 public:
  virtual ~DatasetStore() = default;

  // AlreadyExists if present; InvalidArgument for a bad name (names.h).
  virtual absl::Status CreateDataset(std::string_view name) = 0;

  // Appends `seqs` in one transaction: all are added or none. Each needs a
  // non-empty character and motion_class, points #frames by 34, confidence
  // #frames by 17 (or empty), fps > 0 (InvalidArgument naming the index).
  // Missing dataset: created if `create_if_missing`, else NotFound.
  // Returns the new ids, in the order of `seqs`.
  virtual absl::StatusOr<std::vector<int64_t>> AddSequences(
      std::string_view dataset, const std::vector<SkeletonSequence>& seqs,
      bool create_if_missing) = 0;

  // All datasets, sorted by name.
  virtual absl::StatusOr<std::vector<DatasetInfo>> ListDatasets() const = 0;
  virtual absl::StatusOr<DatasetInfo> GetDataset(std::string_view name)
      const = 0;
  // Summaries in id order (no point data is read).
  virtual absl::StatusOr<std::vector<SequenceSummary>> ListSequences(
      std::string_view dataset) const = 0;
  // Full sequences in id order; DataLoss naming the row id if stored data
  // is inconsistent.
  virtual absl::StatusOr<std::vector<SkeletonSequence>> LoadSequences(
      std::string_view dataset) const = 0;
  // Removes the dataset and its sequences; NotFound if absent.
  virtual absl::Status DeleteDataset(std::string_view name) = 0;

  // The training jobs kept in the same database; lives as long as the store.
  virtual JobStore& jobs() = 0;
};

// Opens or creates the SQLite database `db_file` (its parent directory is
// created). The schema is versioned with PRAGMA user_version; a file with a
// newer schema is refused (FailedPrecondition); a file that is not a SQLite
// database -> DataLoss.
absl::StatusOr<std::unique_ptr<DatasetStore>> OpenSqliteDatasetStore(
    const std::filesystem::path& db_file);

// The checks AddSequences applies to `seqs[index]`, shared by all
// implementations. InvalidArgument naming the index and field.
absl::Status ValidateSequenceForStore(const SkeletonSequence& seq, int index);

}  // namespace toonstyle::store
