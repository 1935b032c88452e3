#include "services/model/model_service.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "absl/strings/str_cat.h"
#include "services/common/convert.h"
#include "services/common/deadline.h"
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

}  // namespace

absl::StatusOr<nnsf::NnsfOptions> OptionsFromProto(const v1::NnsfOptions& in) {
  nnsf::NnsfOptions o;
  if (!in.mode().empty()) o.mode = in.mode();
  if (in.rank() != 0) o.rank = in.rank();
  if (in.alpha() > 0 || (in.alpha() == 0 && in.has_alpha_zero_hint())) o.alpha = in.alpha();
  return o;
}

}  // namespace toonstyle::service
