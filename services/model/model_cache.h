// The model service's loaded model versions and the versions it refused.
//
// Loading verifies every file's SHA-256 (core/store/model_repository.h),
// which costs a read of the whole version: it is done once per version.
// Good versions stay loaded (least recently loaded evicted past
// `capacity`); a refused (corrupt) version is remembered with the reason
// and the fingerprint of its files (names, inodes, sizes, mtimes), and is
// not read again until that fingerprint changes, so a corrupt newest
// version costs one directory listing per request, not a re-hash, and is
// logged once. Version 0 means the newest version that verifies.
//
// Thread-safety: every public method is safe to call from any thread;
// loads run outside the lock (two first requests may both load).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/store/model_repository.h"
#include "core/style/style_model.h"

namespace spdlog {
class logger;
}

namespace toonstyle::service {

struct LoadedModel {
  std::string name;
  int64_t version = 0;
  std::shared_ptr<const style::StyleModel> model;
  std::vector<std::string> warnings;  // e.g. a newer corrupt version skipped
};

class ModelCache {
 public:
  // `repo` must outlive the cache; `logger` may be null.
  ModelCache(const store::ModelRepository* repo, size_t capacity,
             std::shared_ptr<spdlog::logger> logger);

  // version 0 = the newest version that verifies (newer refused ones are
  // named in `warnings`); an explicit refused version is DataLoss with the
  // remembered reason. InvalidArgument for a negative version.
  absl::StatusOr<LoadedModel> Get(const std::string& name, int64_t version);

  // Why (name, version) was refused, if it was and its files have not
  // changed since; nullopt otherwise (also for versions never loaded).
  std::optional<std::string> Refusal(const std::string& name, int64_t version) const;

  // Full loads (read + verify) so far: what remembering saves.
  int64_t loads() const;

 private:
  using Key = std::pair<std::string, int64_t>;
  struct Refused {
    std::string fingerprint;
    std::string reason;
  };
  absl::StatusOr<std::shared_ptr<const style::StyleModel>> GetOne(const std::string& name,
                                                                  int64_t version);

  const store::ModelRepository* repo_;
  const size_t capacity_;
  std::shared_ptr<spdlog::logger> logger_;
  mutable std::mutex mu_;
  std::map<Key, std::shared_ptr<const style::StyleModel>> loaded_;
  std::deque<Key> order_;  // load order of loaded_, oldest first
  std::map<Key, Refused> refused_;
  int64_t loads_ = 0;
};

}  // namespace toonstyle::service
