#include "services/model/model_core.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/skeleton/sequence.h"
#include "services/common/limits.h"

namespace toonstyle::service {

absl::StatusOr<std::unique_ptr<ModelCore>> ModelCore::Create(
    const ModelCoreOptions& options, std::shared_ptr<spdlog::logger> logger) {
  std::unique_ptr<ModelCore> core(new ModelCore());
  core->options_ = options;
  core->logger_ = std::move(logger);
  std::error_code ec;
  std::filesystem::create_directories(options.data_dir, ec);
  if (ec) {
    return absl::FailedPreconditionError(absl::StrCat(
        "cannot create data dir ", options.data_dir.string(), ": ", ec.message()));
  }
  auto ds = store::OpenSqliteDatasetStore(options.data_dir / "datasets.sqlite3");
  if (!ds.ok()) return ds.status();
  core->datasets_ = std::move(*ds);
  auto repo = store::ModelRepository::Open(options.data_dir / "models");
  if (!repo.ok()) return repo.status();
  core->repo_ = std::move(*repo);
  core->models_ = std::make_unique<ModelCache>(core->repo_.get(), options.model_cache_size,
                                               core->logger_);
  int removed = 0;
  if (absl::Status st = core->repo_->RemoveStaleTemp(&removed); !st.ok()) {
    core->logger_->warn("event=stale_temp_cleanup_failed message=\"{}\"",
                        std::string(st.message()));
  } else if (removed > 0) {
    core->logger_->info("event=stale_temp_removed count={}", removed);
  }
  ModelCore* raw = core.get();
  // One process owns the SQLite file: every unfinished job is an orphan of
  // a process that died (kill -9, crash, power loss).
  auto orphans = core->datasets_->jobs().FailInterruptedJobs(
      "interrupted: the model service stopped");
  if (!orphans.ok()) return orphans.status();
  for (const store::JobRecord& j : *orphans) {
    core->logger_->warn("event=job_interrupted job={} model={} message=\"{}\"", j.id,
                        j.model, j.message);
  }
  TrainingJobsOptions job_options;
  job_options.workers = options.training_workers;
  core->jobs_ = std::make_unique<TrainingJobs>(
      job_options, &core->datasets_->jobs(),
      [raw](const JobSpec& spec, JobControl& control) { return raw->RunJob(spec, control); },
      core->logger_);
  return core;
}

void ModelCore::Shutdown() { jobs_->Shutdown(); }

absl::StatusOr<std::vector<int64_t>> ModelCore::AddSequences(
    const std::string& dataset, const std::vector<SkeletonSequence>& seqs,
    bool create_if_missing) {
  if (absl::Status st = CheckName("dataset", "dataset name", dataset); !st.ok()) return st;
  if (seqs.empty()) return absl::InvalidArgumentError("sequences: none given");
  for (size_t i = 0; i < seqs.size(); ++i) {
    const SkeletonSequence& s = seqs[i];
    auto where = [&] { return absl::StrCat("sequences[", i, "]"); };
    if (s.character.empty() || s.motion_class.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where(), ": needs a character and a motion_class"));
    }
    if (absl::Status st = ValidateSequence(s); !st.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(where(), ": ", st.message()));
    }
    if (absl::Status st = RequireComplete(s); !st.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(
          where(), ": ", st.message(), " (training data needs every key point)"));
    }
    if (s.space == CoordinateSpace::kTemplate) {
      return absl::InvalidArgumentError(absl::StrCat(
          where(), ": in template space; add sequences in their own proportions"));
    }
    if (s.num_frames() < 1) {
      return absl::InvalidArgumentError(absl::StrCat(where(), ": no frames"));
    }
  }
  return datasets_->AddSequences(dataset, seqs, create_if_missing);
}

absl::StatusOr<JobSnapshot> ModelCore::StartTraining(const JobSpec& spec) {
  std::string error;
  if (!spec.options.IsValid(&error)) {
    return absl::InvalidArgumentError(absl::StrCat("options: ", error));
  }
  if (absl::Status st = CheckName("model", "model name", spec.model); !st.ok()) return st;
  if (absl::Status st = CheckName("dataset", "dataset name", spec.dataset); !st.ok()) return st;
  const ModelLimits& lim = options_.limits;
  for (absl::Status st :
       {CheckLimit("options.rank", spec.options.rank, lim.max_rank, "max_rank"),
        CheckLimit("options.max_iter", spec.options.max_iter, lim.max_iter, "max_iter",
                   "iterations"),
        CheckLimit("options.pooled_iter", spec.options.pooled_iter, lim.max_iter, "max_iter",
                   "iterations"),
        CheckLimit("options.encode_iter", spec.options.encode_iter, lim.max_encode_iter,
                   "max_encode_iter", "iterations")}) {
    if (!st.ok()) return st;
  }
  // The repository validates names on write; check early for a clear error.
  auto versions = repo_->ListVersions(spec.model);
  if (!versions.ok() && versions.status().code() != absl::StatusCode::kNotFound) {
    return versions.status();
  }
  auto info = datasets_->GetDataset(spec.dataset);
  if (!info.ok()) return info.status();
  if (info->num_sequences == 0) {
    return absl::FailedPreconditionError(
        absl::StrCat("dataset '", spec.dataset, "' has no sequences"));
  }
  // Eq. 6 has one weight per class direction kept: min(classes, rank).
  const size_t weights =
      std::min(info->motion_classes.size(), static_cast<size_t>(spec.options.rank));
  if (!spec.options.psi.empty() && spec.options.psi.size() != weights) {
    return absl::InvalidArgumentError(absl::StrCat(
        "options.psi: ", spec.options.psi.size(), " weights given, dataset '", spec.dataset,
        "' with ", info->motion_classes.size(), " motion classes at rank ", spec.options.rank,
        " needs min(classes, rank) = ", weights, " (or none)"));
  }
  // A soft cap (two calls at once may both pass it): what the workers have
  // not finished yet.
  absl::StatusOr<std::vector<JobSnapshot>> jobs = jobs_->List();
  if (!jobs.ok()) return jobs.status();
  const int64_t pending = std::count_if(jobs->begin(), jobs->end(),
                                        [](const JobSnapshot& j) { return !j.terminal(); });
  if (pending >= options_.limits.max_jobs) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "StartTraining: ", pending, " training jobs already queued or running, this server's "
        "limit (--max_jobs); retry later or cancel one"));
  }
  absl::StatusOr<JobSnapshot> snap = jobs_->Submit(spec);
  if (!snap.ok()) return snap.status();
  logger_->info("event=job_queued job={} model={} dataset={} rank={}", snap->id,
                spec.model, spec.dataset, spec.options.rank);
  return snap;
}

absl::StatusOr<int64_t> ModelCore::RunJob(const JobSpec& spec, JobControl& control) {
  logger_->info("event=job_started model={} dataset={}", spec.model, spec.dataset);
  auto seqs = datasets_->LoadSequences(spec.dataset);
  if (!seqs.ok()) return seqs.status();
  nnsf::NnsfOptions options = spec.options;
  options.num_threads = std::max(1, options_.training_threads);
  auto progress = [&](std::string_view stage, const nnsf::IterationRecord& rec) {
    const int max_iter = stage == "pooled" ? options.pooled_iter : options.max_iter;
    control.Report(std::string(stage), max_iter, rec);
    return !control.cancelled();
  };
  auto model = style::TrainStyleModel(*seqs, options, progress);
  if (!model.ok()) {
    if (control.cancelled()) {
      logger_->info("event=job_cancelled model={}", spec.model);
      return absl::CancelledError(model.status().message());
    }
    logger_->error("event=job_failed model={} message=\"{}\"", spec.model,
                   std::string(model.status().message()));
    return model.status();
  }
  if (control.cancelled()) return absl::CancelledError("cancelled");
  nlohmann::json meta = style::ModelMeta(*model);
  meta["dataset"] = spec.dataset;
  auto version = repo_->WriteVersion(spec.model, meta, style::ModelMatrices(*model));
  if (!version.ok()) {
    logger_->error("event=model_write_failed model={} message=\"{}\"", spec.model,
                   std::string(version.status().message()));
    return version.status();
  }
  logger_->info("event=job_succeeded model={} version={} objective={}", spec.model,
                *version, model->training_summary.value("objective", 0.0));
  return version;
}

absl::StatusOr<LoadedModel> ModelCore::GetModel(const std::string& name,
                                                int64_t version) {
  return models_->Get(name, version);
}

}  // namespace toonstyle::service
