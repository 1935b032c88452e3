// The model service's one core object: datasets (SQLite), the model
// repository, training jobs and a cache of loaded models. It holds no gRPC
// types; model_service.cc adapts it to toonstyle.v1.ModelService.
//
// Layout under `data_dir`: datasets.sqlite3 and models/<model>/<version>/.
// A model handle (shared_ptr<const StyleModel>) is held for one request only;
// loading verifies every file's checksum, and a version that fails is refused
// while the newest good version keeps serving.
//
// Thread-safety: every public method is safe to call from any thread.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/store/dataset_store.h"
#include "core/store/model_repository.h"
#include "core/style/style_model.h"
#include "services/model/model_cache.h"
#include "services/model/training_jobs.h"

namespace spdlog {
class logger;
}

namespace toonstyle::service {

// Per-request limits of the model service (services/common/limits.h): a
// request over one is ResourceExhausted naming the flag of the same name.
struct ModelLimits {
  // NnsfOptions.rank (k) of a training request (--max_rank).
  int max_rank = 256;
  // max_iter and pooled_iter, iterations per training stage (--max_iter).
  int max_iter = 20'000;
  // encode_iter of a training request, Translate and Encode (--max_encode_iter).
  int max_encode_iter = 10'000;
  // Frames of one sequence in AddSequences, Translate and Encode (--max_frames).
  int max_frames = 100'000;
  // Sequences in one AddSequences request (--max_sequences).
  int max_sequences = 10'000;
  // Training jobs queued or running at once (--max_jobs); StartTraining
  // beyond it is refused, so a burst cannot queue hundreds of jobs.
  int max_jobs = 16;
};

struct ModelCoreOptions {
  std::filesystem::path data_dir = "toonstyle-data";  // datasets + models
  int training_workers = 1;   // jobs trained at once
  int training_threads = 2;   // threads per job (NnsfOptions::num_threads)
  size_t model_cache_size = 8;  // loaded model versions kept in memory
  ModelLimits limits;
};

class ModelCore {
 public:
  static absl::StatusOr<std::unique_ptr<ModelCore>> Create(
      const ModelCoreOptions& options, std::shared_ptr<spdlog::logger> logger);

  store::DatasetStore& datasets() { return *datasets_; }
  const store::ModelRepository& repository() const { return *repo_; }
  TrainingJobs& jobs() { return *jobs_; }
  const ModelLimits& limits() const { return options_.limits; }

  // Adds complete, labelled sequences (error names the index).
  absl::StatusOr<std::vector<int64_t>> AddSequences(
      const std::string& dataset, const std::vector<SkeletonSequence>& seqs,
      bool create_if_missing);

  // Validates and queues a training job: the options (IsValid), the limits
  // (rank, iterations), the names, and psi's length against the dataset's
  // classes (min(classes, rank) weights), so a bad job fails here and not
  // inside the worker.
  absl::StatusOr<JobSnapshot> StartTraining(const JobSpec& spec);

  // version 0 = newest good version (model_cache.h: a refused version is
  // remembered until its files change).
  absl::StatusOr<LoadedModel> GetModel(const std::string& name, int64_t version);
  const ModelCache& models() const { return *models_; }

  void Shutdown();

 private:
  ModelCore() = default;
  absl::StatusOr<int64_t> RunJob(const JobSpec& spec, JobControl& control);

  ModelCoreOptions options_;
  std::shared_ptr<spdlog::logger> logger_;
  std::unique_ptr<store::DatasetStore> datasets_;
  std::unique_ptr<store::ModelRepository> repo_;
  std::unique_ptr<ModelCache> models_;
  std::unique_ptr<TrainingJobs> jobs_;
};

}  // namespace toonstyle::service
