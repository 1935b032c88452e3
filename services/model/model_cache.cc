#include "services/model/model_cache.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace toonstyle::service {

ModelCache::ModelCache(const store::ModelRepository* repo, size_t capacity,
                       std::shared_ptr<spdlog::logger> logger)
    : repo_(repo), capacity_(std::max<size_t>(1, capacity)), logger_(std::move(logger)) {}

int64_t ModelCache::loads() const {
  std::lock_guard<std::mutex> lock(mu_);
  return loads_;
}

std::optional<std::string> ModelCache::Refusal(const std::string& name,
                                               int64_t version) const {
  Refused refused;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = refused_.find({name, version});
    if (it == refused_.end()) return std::nullopt;
    refused = it->second;
  }
  absl::StatusOr<std::string> now = repo_->Fingerprint(name, version);
  if (!now.ok() || *now != refused.fingerprint) return std::nullopt;
  return refused.reason;
}

absl::StatusOr<std::shared_ptr<const style::StyleModel>> ModelCache::GetOne(
    const std::string& name, int64_t version) {
  const Key key{name, version};
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = loaded_.find(key);
    if (it != loaded_.end()) return it->second;
  }
  // Taken before the read: a change during the load shows at the next call.
  absl::StatusOr<std::string> fingerprint = repo_->Fingerprint(name, version);
  if (!fingerprint.ok()) return fingerprint.status();
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = refused_.find(key);
    if (it != refused_.end() && it->second.fingerprint == *fingerprint) {
      return absl::DataLossError(it->second.reason);
    }
    ++loads_;
  }
  absl::StatusOr<std::shared_ptr<const style::StyleModel>> model =
      [&]() -> absl::StatusOr<std::shared_ptr<const style::StyleModel>> {
    auto loaded = repo_->Load(name, version);
    if (!loaded.ok()) return loaded.status();
    auto m = style::ModelFromVersion(*loaded);
    if (!m.ok()) return m.status();
    return std::make_shared<const style::StyleModel>(*std::move(m));
  }();
  std::lock_guard<std::mutex> lock(mu_);
  if (!model.ok()) {
    if (model.status().code() == absl::StatusCode::kDataLoss) {
      if (logger_) {
        logger_->warn("event=model_version_refused model={} version={} message=\"{}\"", name,
                      version, std::string(model.status().message()));
      }
      refused_[key] = {*fingerprint, std::string(model.status().message())};
    }
    return model.status();
  }
  refused_.erase(key);
  if (loaded_.emplace(key, *model).second) {
    order_.push_back(key);
    while (order_.size() > capacity_) {
      loaded_.erase(order_.front());
      order_.pop_front();
    }
  }
  return model;
}

absl::StatusOr<LoadedModel> ModelCache::Get(const std::string& name, int64_t version) {
  if (version < 0) {
    return absl::InvalidArgumentError(absl::StrCat("version ", version, " is negative"));
  }
  LoadedModel out;
  out.name = name;
  if (version > 0) {
    auto model = GetOne(name, version);
    if (!model.ok()) return model.status();
    out.version = version;
    out.model = *std::move(model);
    return out;
  }
  auto versions = repo_->ListVersions(name);
  if (!versions.ok()) return versions.status();
  if (versions->empty()) {
    return absl::NotFoundError(absl::StrCat("model '", name, "' has no versions"));
  }
  std::vector<std::string> problems;
  for (auto v = versions->rbegin(); v != versions->rend(); ++v) {
    auto model = GetOne(name, *v);
    if (model.ok()) {
      out.version = *v;
      out.model = *std::move(model);
      for (const std::string& p : problems) out.warnings.push_back("skipped: " + p);
      return out;
    }
    // A version deleted since the listing is skipped like a corrupt one.
    if (!absl::IsDataLoss(model.status()) && !absl::IsNotFound(model.status())) {
      return model.status();
    }
    problems.push_back(std::string(model.status().message()));
  }
  return absl::DataLossError(absl::StrCat("no version of model '", name,
                                          "' verifies: ", absl::StrJoin(problems, "; ")));
}

}  // namespace toonstyle::service
