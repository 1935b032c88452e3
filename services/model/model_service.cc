#include "services/model/model_service.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "absl/strings/str_cat.h"
#include "services/common/convert.h"
#include "services/common/deadline.h"
#include "services/common/limits.h"
#include "services/common/status.h"

namespace toonstyle::service {
namespace {

void FillDataset(const store::DatasetInfo& in, v1::Dataset* out) {
  out->set_name(in.name);
  out->set_num_sequences(in.num_sequences);
  out->set_num_frames(in.num_frames);
  for (const auto& c : in.characters) out->add_characters(c);
  for (const auto& m : in.motion_classes) out->add_motion_classes(m);
}

v1::JobState ToProto(JobState s) {
  switch (s) {
    case JobState::kQueued: return v1::JOB_STATE_QUEUED;
    case JobState::kRunning: return v1::JOB_STATE_RUNNING;
    case JobState::kSucceeded: return v1::JOB_STATE_SUCCEEDED;
    case JobState::kFailed: return v1::JOB_STATE_FAILED;
    case JobState::kCancelled: return v1::JOB_STATE_CANCELLED;
  }
  return v1::JOB_STATE_UNSPECIFIED;
}

void FillJob(const JobSnapshot& s, v1::Job* out) {
  out->set_id(s.id);
  out->set_model(s.spec.model);
  out->set_dataset(s.spec.dataset);
  out->set_state(ToProto(s.state));
  out->set_iteration(s.iteration);
  out->set_max_iter(s.max_iter);
  out->set_objective(s.objective);
  out->set_stage(s.stage);
  out->set_message(s.message);
  out->set_version(s.version);
  out->set_total_iterations(s.total_iterations);
  out->set_created_at(s.created_at);
}

void FillVersion(int64_t version, const nlohmann::json& meta, v1::ModelVersion* out) {
  out->set_version(version);
  out->set_mode(meta.value("mode", ""));
  out->set_rank(meta.value("rank", 0));
  if (meta.contains("characters") && meta["characters"].is_array()) {
    for (const auto& c : meta["characters"]) {
      if (c.is_string()) out->add_characters(c.get<std::string>());
    }
  }
  if (meta.contains("motion_classes") && meta["motion_classes"].is_array()) {
    for (const auto& c : meta["motion_classes"]) {
      if (c.is_string()) out->add_motion_classes(c.get<std::string>());
    }
  }
  out->set_meta_json(meta.dump(2));
}

// A sequence's frame count against the server's limit, before converting it.
absl::Status CheckFrames(absl::string_view field, const v1::SkeletonSequence& seq,
                         const ModelLimits& limits) {
  return CheckLimit(absl::StrCat(field, ".num_frames"), seq.num_frames(), limits.max_frames,
                    "max_frames", "frames");
}

// encode_iter of Translate and Encode: 0 = the model's default.
absl::Status CheckEncodeIter(int encode_iter, const ModelLimits& limits) {
  if (encode_iter < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "encode_iter: must be >= 0 (0 = the model's default), got ", encode_iter));
  }
  return CheckLimit("encode_iter", encode_iter, limits.max_encode_iter, "max_encode_iter",
                    "iterations");
}

}  // namespace

absl::StatusOr<nnsf::NnsfOptions> OptionsFromProto(const v1::NnsfOptions& in) {
  // Empty mode: the project's default; an explicit mode: the paper's
  // translation unless the translation fields say otherwise.
  nnsf::NnsfOptions o = in.mode().empty() ? style::DefaultTranslationOptions() : nnsf::NnsfOptions{};
  if (!in.mode().empty()) o.mode = in.mode();
  if (in.has_gamma()) o.gamma = in.gamma();
  if (in.class_refresh() != 0) o.class_refresh = in.class_refresh();
  if (in.align_stride() != 0) o.align_stride = in.align_stride();
  if (!in.transfer().empty()) o.transfer = in.transfer();
  if (in.has_timing()) o.timing = in.timing();
  if (in.has_smooth_seconds()) o.smooth_seconds = in.smooth_seconds();
  if (in.rank() != 0) o.rank = in.rank();
  if (in.has_alpha()) o.alpha = in.alpha();
  if (in.has_beta()) o.beta = in.beta();
  if (in.max_iter() != 0) o.max_iter = in.max_iter();
  if (in.has_tol()) o.tol = in.tol();
  if (in.step_rule() == "lipschitz") {
    o.step_rule = nnsf::StepRule::kLipschitz;
  } else if (!in.step_rule().empty() && in.step_rule() != "adaptive") {
    return absl::InvalidArgumentError(absl::StrCat(
        "options.step_rule: '", in.step_rule(), "' (expected adaptive or lipschitz)"));
  }
  if (in.seed() != 0) o.seed = in.seed();
  if (in.has_ridge()) o.ridge = in.ridge();
  if (in.pooled_iter() != 0) o.pooled_iter = in.pooled_iter();
  if (in.encode_iter() != 0) o.encode_iter = in.encode_iter();
  if (in.init() == "nndsvd") {
    o.init = nnsf::InitMethod::kNndsvd;
  } else if (!in.init().empty() && in.init() != "random") {
    return absl::InvalidArgumentError(
        absl::StrCat("options.init: '", in.init(), "' (expected random or nndsvd)"));
  }
  o.psi.assign(in.psi().begin(), in.psi().end());
  std::string error;
  if (!o.IsValid(&error)) return absl::InvalidArgumentError(absl::StrCat("options: ", error));
  return o;
}

grpc::Status ModelServiceImpl::Fail(const char* rpc, const absl::Status& status) const {
  logger_->debug("event=request_failed rpc={} code={} message=\"{}\"", rpc,
                 absl::StatusCodeToString(status.code()), std::string(status.message()));
  return ToGrpcStatus(status);
}

grpc::Status ModelServiceImpl::CreateDataset(grpc::ServerContext*,
                                             const v1::CreateDatasetRequest* req,
                                             v1::Dataset* resp) {
  if (absl::Status st = CheckName("name", "dataset name", req->name()); !st.ok()) {
    return Fail("CreateDataset", st);
  }
  if (absl::Status st = core_->datasets().CreateDataset(req->name()); !st.ok()) {
    return Fail("CreateDataset", st);
  }
  auto info = core_->datasets().GetDataset(req->name());
  if (!info.ok()) return Fail("CreateDataset", info.status());
  FillDataset(*info, resp);
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::AddSequences(grpc::ServerContext*,
                                            const v1::AddSequencesRequest* req,
                                            v1::AddSequencesResponse* resp) {
  if (absl::Status st = CheckName("dataset", "dataset name", req->dataset()); !st.ok()) {
    return Fail("AddSequences", st);
  }
  if (absl::Status st = CheckLimit("sequences", req->sequences_size(),
                                   core_->limits().max_sequences, "max_sequences", "sequences");
      !st.ok()) {
    return Fail("AddSequences", st);
  }
  for (int i = 0; i < req->sequences_size(); ++i) {
    absl::Status st =
        CheckFrames(absl::StrCat("sequences[", i, "]"), req->sequences(i), core_->limits());
    if (!st.ok()) return Fail("AddSequences", st);
  }
  std::vector<SkeletonSequence> seqs;
  seqs.reserve(req->sequences_size());
  for (int i = 0; i < req->sequences_size(); ++i) {
    auto s = FromProto(req->sequences(i), absl::StrCat("sequences[", i, "]"));
    if (!s.ok()) return Fail("AddSequences", s.status());
    seqs.push_back(std::move(*s));
  }
  auto ids = core_->AddSequences(req->dataset(), seqs, req->create_if_missing());
  if (!ids.ok()) return Fail("AddSequences", ids.status());
  for (int64_t id : *ids) resp->add_ids(id);
  auto info = core_->datasets().GetDataset(req->dataset());
  if (!info.ok()) return Fail("AddSequences", info.status());
  FillDataset(*info, resp->mutable_dataset());
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::ListDatasets(grpc::ServerContext*,
                                            const v1::ListDatasetsRequest*,
                                            v1::ListDatasetsResponse* resp) {
  auto list = core_->datasets().ListDatasets();
  if (!list.ok()) return Fail("ListDatasets", list.status());
  for (const auto& d : *list) FillDataset(d, resp->add_datasets());
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::GetDataset(grpc::ServerContext*,
                                          const v1::GetDatasetRequest* req,
                                          v1::GetDatasetResponse* resp) {
  if (absl::Status st = CheckName("name", "dataset name", req->name()); !st.ok()) {
    return Fail("GetDataset", st);
  }
  auto info = core_->datasets().GetDataset(req->name());
  if (!info.ok()) return Fail("GetDataset", info.status());
  FillDataset(*info, resp->mutable_dataset());
  auto seqs = core_->datasets().ListSequences(req->name());
  if (!seqs.ok()) return Fail("GetDataset", seqs.status());
  for (const auto& s : *seqs) {
    auto* o = resp->add_sequences();
    o->set_id(s.id);
    o->set_character(s.character);
    o->set_motion_class(s.motion_class);
    o->set_num_frames(s.num_frames);
    o->set_fps(s.fps);
  }
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::DeleteDataset(grpc::ServerContext*,
                                             const v1::DeleteDatasetRequest* req,
                                             v1::DeleteDatasetResponse*) {
  if (absl::Status st = CheckName("name", "dataset name", req->name()); !st.ok()) {
    return Fail("DeleteDataset", st);
  }
  if (absl::Status st = core_->datasets().DeleteDataset(req->name()); !st.ok()) {
    return Fail("DeleteDataset", st);
  }
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::StartTraining(grpc::ServerContext*,
                                             const v1::TrainRequest* req,
                                             v1::StartTrainingResponse* resp) {
  auto options = OptionsFromProto(req->options());
  if (!options.ok()) return Fail("StartTraining", options.status());
  // Names, limits and psi against the dataset: ModelCore::StartTraining.
  auto job = core_->StartTraining({req->model(), req->dataset(), *options});
  if (!job.ok()) return Fail("StartTraining", job.status());
  FillJob(*job, resp->mutable_job());
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::WatchJob(grpc::ServerContext* ctx,
                                        const v1::WatchJobRequest* req,
                                        grpc::ServerWriter<v1::JobEvent>* writer) {
  auto snap = core_->jobs().Get(req->id());
  if (!snap.ok()) return Fail("WatchJob", snap.status());
  uint64_t seen = 0;
  for (;;) {
    if (absl::Status st = CheckAlive(ctx, "watching job " + req->id()); !st.ok()) {
      // The job goes on; only this watcher stops.
      return ToGrpcStatus(st);
    }
    auto next = core_->jobs().WaitForChange(req->id(), seen, std::chrono::milliseconds(250));
    if (!next.ok()) return Fail("WatchJob", next.status());
    if (next->sequence > seen) {
      seen = next->sequence;
      v1::JobEvent ev;
      FillJob(*next, ev.mutable_job());
      if (next->point) {
        auto* p = ev.mutable_point();
        p->set_iteration(next->point->iteration);
        p->set_objective(next->point->objective);
        p->set_reconstruction(next->point->reconstruction);
        p->set_sparsity(next->point->sparsity);
        p->set_step(next->point->step);
      }
      if (!writer->Write(ev)) return grpc::Status::OK;  // client went away
    }
    if (next->terminal()) return grpc::Status::OK;
  }
}

grpc::Status ModelServiceImpl::CancelJob(grpc::ServerContext*,
                                         const v1::CancelJobRequest* req, v1::Job* resp) {
  auto snap = core_->jobs().Cancel(req->id());
  if (!snap.ok()) return Fail("CancelJob", snap.status());
  FillJob(*snap, resp);
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::GetJob(grpc::ServerContext*, const v1::GetJobRequest* req,
                                      v1::Job* resp) {
  auto snap = core_->jobs().Get(req->id());
  if (!snap.ok()) return Fail("GetJob", snap.status());
  FillJob(*snap, resp);
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*,
                                        v1::ListJobsResponse* resp) {
  auto jobs = core_->jobs().List();
  if (!jobs.ok()) return Fail("ListJobs", jobs.status());
  for (const auto& s : *jobs) FillJob(s, resp->add_jobs());
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::ListModels(grpc::ServerContext*, const v1::ListModelsRequest*,
                                          v1::ListModelsResponse* resp) {
  auto models = core_->repository().ListModels();
  if (!models.ok()) return Fail("ListModels", models.status());
  for (const auto& name : *models) {
    auto* info = resp->add_models();
    info->set_name(name);
    auto versions = core_->repository().ListVersions(name);
    if (!versions.ok()) continue;
    for (int64_t v : *versions) {
      auto meta = core_->repository().ReadMeta(name, v);
      v1::ModelVersion* out = info->add_versions();
      if (!meta.ok()) {  // listed, but refused: the reason is all there is
        out->set_version(v);
        out->set_refused(std::string(meta.status().message()));
        continue;
      }
      FillVersion(v, *meta, out);
      if (auto refusal = core_->models().Refusal(name, v)) out->set_refused(*refusal);
    }
  }
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::GetModel(grpc::ServerContext*, const v1::GetModelRequest* req,
                                        v1::GetModelResponse* resp) {
  if (absl::Status st = CheckName("name", "model name", req->name()); !st.ok()) {
    return Fail("GetModel", st);
  }
  auto loaded = core_->GetModel(req->name(), req->version());
  if (!loaded.ok()) return Fail("GetModel", loaded.status());
  auto meta = core_->repository().ReadMeta(req->name(), loaded->version);
  if (!meta.ok()) return Fail("GetModel", meta.status());
  resp->set_name(req->name());
  FillVersion(loaded->version, *meta, resp->mutable_version());
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::Translate(grpc::ServerContext*,
                                         const v1::TranslateRequest* req,
                                         v1::TranslateResponse* resp) {
  if (req->target_character().empty()) {
    return Fail("Translate", absl::InvalidArgumentError("target_character: empty"));
  }
  for (absl::Status st : {CheckName("model", "model name", req->model()),
                          CheckEncodeIter(req->encode_iter(), core_->limits()),
                          CheckFrames("source", req->source(), core_->limits())}) {
    if (!st.ok()) return Fail("Translate", st);
  }
  auto source = FromProto(req->source(), "source");
  if (!source.ok()) return Fail("Translate", source.status());
  auto loaded = core_->GetModel(req->model(), req->version());
  if (!loaded.ok()) return Fail("Translate", loaded.status());
  style::TranslateOptions opts;
  opts.encode_iter = req->encode_iter();
  auto out = style::Translate(*loaded->model, *source, req->source_character(),
                              req->target_character(), opts);
  if (!out.ok()) return Fail("Translate", out.status());
  ToProto(out->sequence, resp->mutable_sequence());
  ToProto(out->template_sequence, resp->mutable_template_sequence());
  resp->set_encode_objective(out->encode_objective);
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::Encode(grpc::ServerContext*, const v1::EncodeRequest* req,
                                      v1::EncodeResponse* resp) {
  for (absl::Status st : {CheckName("model", "model name", req->model()),
                          CheckEncodeIter(req->encode_iter(), core_->limits()),
                          CheckFrames("sequence", req->sequence(), core_->limits())}) {
    if (!st.ok()) return Fail("Encode", st);
  }
  auto seq = FromProto(req->sequence(), "sequence");
  if (!seq.ok()) return Fail("Encode", seq.status());
  auto loaded = core_->GetModel(req->model(), req->version());
  if (!loaded.ok()) return Fail("Encode", loaded.status());
  auto enc = style::Encode(*loaded->model, *seq, req->character(), req->encode_iter());
  if (!enc.ok()) return Fail("Encode", enc.status());
  resp->set_num_frames(static_cast<int>(enc->codes.rows()));
  resp->set_rank(static_cast<int>(enc->codes.cols()));
  for (Eigen::Index r = 0; r < enc->codes.rows(); ++r) {
    for (Eigen::Index c = 0; c < enc->codes.cols(); ++c) resp->add_codes(enc->codes(r, c));
  }
  resp->set_objective(enc->objective);
  return grpc::Status::OK;
}

}  // namespace toonstyle::service
