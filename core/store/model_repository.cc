// ModelRepository: temp dir + fsync + rename-without-replace as the commit
// point; sha256 (OpenSSL) per file so that bit rot or a torn copy is caught
// at load time instead of producing a silently wrong model.
#include "core/store/model_repository.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <mutex>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/store/file_util.h"
#include "core/store/names.h"
#include "core/store/npy.h"
#include "core/store/strings.h"

namespace toonstyle::store {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Process-wide, so that two instances on one root also cooperate.
std::mutex& WriteMutex() {
  static std::mutex mu;
  return mu;
}
// A committed version's directory name: digits, no leading zero, fits.
bool ParseVersionName(std::string_view name, int64_t* v) {
  if (name.empty() || name.size() > 18 || name[0] == '0') return false;
  int64_t x = 0;
  for (char c : name) {
    if (c < '0' || c > '9') return false;
    x = x * 10 + (c - '0');
  }
  *v = x;
  return true;
}

absl::Status DataLoss(std::string_view model, int64_t version,
                      std::string_view what) {
  return absl::DataLossError(
      absl::StrCat("model '", Sv(model), "' version ", version, ": ", Sv(what)));
}

// `root`/`model`/`version` when that version's directory exists (the name
// checked first); else NotFound, or the name's InvalidArgument.
absl::StatusOr<fs::path> VersionDir(const fs::path& root, std::string_view model, int64_t version) {
  if (absl::Status st = ValidateName("model name", model); !st.ok()) return st;
  const fs::path dir = root / std::string(model) / std::to_string(version);
  std::error_code ec;
  if (version <= 0 || !fs::is_directory(dir, ec)) {
    return absl::NotFoundError(absl::StrCat("model '", Sv(model), "' has no version ", version));
  }
  return dir;
}

}  // namespace

ModelRepository::ModelRepository(fs::path root, Options options)
    : root_(std::move(root)), options_(std::move(options)) {}

absl::StatusOr<std::unique_ptr<ModelRepository>> ModelRepository::Open(
    const fs::path& root) {
  return Open(root, Options{});
}

absl::StatusOr<std::unique_ptr<ModelRepository>> ModelRepository::Open(
    const fs::path& root, Options options) {
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec) return ErrnoStatus(ec.value(), "cannot create repository root", root);
  if (!fs::is_directory(root, ec)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "repository root '", root.string(), "' is not a directory"));
  }
  fs::path abs = fs::absolute(root, ec);
  if (ec) abs = root;
  return std::unique_ptr<ModelRepository>(
      new ModelRepository(abs.lexically_normal(), std::move(options)));
}

absl::StatusOr<int64_t> ModelRepository::WriteVersion(
    std::string_view model, const json& meta,
    const std::map<std::string, Eigen::MatrixXd>& matrices) {
  if (absl::Status st = ValidateName("model name", model); !st.ok()) return st;
  if (!meta.is_object() && !meta.is_null()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "meta for model '", Sv(model), "' must be a JSON object, got ",
        meta.type_name()));
  }
  for (const auto& [name, m] : matrices) {
    if (absl::Status st = ValidateName("matrix name", name); !st.ok()) {
      return st;
    }
  }
  const std::string model_name(model);
  const fs::path model_dir = root_ / model_name;
  std::error_code ec;
  fs::create_directories(model_dir, ec);
  if (ec) return ErrnoStatus(ec.value(), "cannot create", model_dir);

  // Registered before it exists, so RemoveStaleTemp never races it; whatever
  // happens below (short of a crash), the temp dir goes away.
  const ScopedWorkDir work(model_dir / absl::StrCat(".tmp-", RandomHex()));
  const fs::path& tmp = work.path();
  auto hook = [&](std::string_view stage) {
    if (options_.fault_injection) options_.fault_injection(stage);
  };
  auto write = [&](const fs::path& p, std::string_view bytes) {
    if (options_.sync) return WriteFileSynced(p, bytes);
    std::FILE* f = std::fopen(p.c_str(), "wb");
    if (f == nullptr) return ErrnoStatus(errno, "cannot create", p);
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    return std::fclose(f) == 0 && ok ? absl::OkStatus()
                                     : ErrnoStatus(errno, "cannot write", p);
  };

  if (::mkdir(tmp.c_str(), 0755) != 0) {
    return ErrnoStatus(errno, "cannot create temp dir", tmp);
  }
  hook("tmp_created");
  json files = json::object();
  for (const auto& [name, m] : matrices) {
    const std::string file = name + ".npy";
    const std::string bytes = EncodeNpy(m);
    if (absl::Status st = write(tmp / file, bytes); !st.ok()) return st;
    files[file] = {{"sha256", Sha256Hex(bytes)},
                   {"shape", {m.rows(), m.cols()}},
                   {"bytes", bytes.size()}};
    hook(absl::StrCat("file_written:", file));
  }

  std::lock_guard<std::mutex> lock(WriteMutex());
  for (int attempt = 0; attempt < 1000; ++attempt) {
    absl::StatusOr<std::vector<int64_t>> versions = ListVersions(model);
    if (!versions.ok()) return versions.status();
    const int64_t v = versions->empty() ? 1 : versions->back() + 1;
    std::string meta_text;
    try {
      json full = meta.is_null() ? json::object() : meta;
      full["model"] = model_name;
      full["version"] = v;
      full["created_at"] = NowIso8601Utc();
      full["files"] = files;
      meta_text = full.dump(2) + "\n";
    } catch (const json::exception& e) {
      return absl::InvalidArgumentError(absl::StrCat(
          "meta for model '", Sv(model), "' cannot be serialized: ", e.what()));
    }
    if (absl::Status st = write(tmp / "meta.json", meta_text); !st.ok()) {
      return st;
    }
    hook("meta_written");
    if (options_.sync) {
      if (absl::Status st = SyncDirectory(tmp); !st.ok()) return st;
    }
    hook("before_rename");
    const fs::path target = model_dir / std::to_string(v);
    const int err = RenameNoReplace(tmp, target);
    if (err == EEXIST || err == ENOTEMPTY) continue;  // another process won v
    if (err != 0) return ErrnoStatus(err, "cannot commit version to", target);
    if (options_.sync) {
      if (absl::Status st = SyncDirectory(model_dir); !st.ok()) return st;
    }
    hook("renamed");
    return v;
  }
  return absl::AbortedError(absl::StrCat(
      "model '", Sv(model), "': gave up after 1000 version-number collisions"));
}

absl::StatusOr<ModelRepository::Version> ModelRepository::LoadVerified(
    const std::string& model, int64_t version) const {
  const fs::path dir = root_ / model / std::to_string(version);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return absl::NotFoundError(
        absl::StrCat("model '", Sv(model), "' has no version ", version));
  }
  absl::StatusOr<json> meta = ReadMeta(model, version);
  if (!meta.ok()) return meta.status();
  Version out{model, version, *meta, {}};
  try {
    if (!meta->is_object()) return DataLoss(model, version, "meta.json is not an object");
    if (meta->value("model", std::string()) != model ||
        meta->value("version", int64_t{-1}) != version) {
      return DataLoss(model, version,
                      "meta.json names another model/version (copied?)");
    }
    if (!meta->contains("files") || !(*meta)["files"].is_object()) {
      return DataLoss(model, version, "meta.json has no \"files\" object");
    }
    for (const auto& [file, info] : (*meta)["files"].items()) {
      const std::string stem = file.size() > 4 && file.ends_with(".npy")
                                   ? file.substr(0, file.size() - 4)
                                   : std::string();
      if (!ValidateName("file", stem).ok()) {
        return DataLoss(model, version, absl::StrCat("meta.json lists a bad "
                                                     "file name '", file, "'"));
      }
      absl::StatusOr<std::string> bytes = ReadWholeFile(dir / file);
      if (!bytes.ok()) {
        return DataLoss(model, version,
                        absl::StrCat(file, " is missing or unreadable: ",
                                     bytes.status().message()));
      }
      const uint64_t want_bytes = info.at("bytes").get<uint64_t>();
      if (bytes->size() != want_bytes) {
        return DataLoss(model, version,
                        absl::StrCat(file, " has ", bytes->size(),
                                     " bytes, meta.json says ", want_bytes));
      }
      const std::string want_sha = info.at("sha256").get<std::string>();
      const std::string sha = Sha256Hex(*bytes);
      if (sha != want_sha) {
        return DataLoss(model, version,
                        absl::StrCat(file, " sha256 mismatch: meta.json says ",
                                     want_sha, ", file has ", sha));
      }
      absl::StatusOr<Eigen::MatrixXd> m = DecodeNpy(*bytes);
      if (!m.ok()) {
        return DataLoss(model, version,
                        absl::StrCat(file, ": ", m.status().message()));
      }
      const auto shape = info.at("shape").get<std::vector<int64_t>>();
      if (shape.size() != 2 || shape[0] != m->rows() || shape[1] != m->cols()) {
        return DataLoss(model, version,
                        absl::StrCat(file, " is ", m->rows(), " by ", m->cols(),
                                     ", meta.json shape is [",
                                     absl::StrJoin(shape, ", "), "]"));
      }
      out.matrices.emplace(stem, *std::move(m));
    }
  } catch (const json::exception& e) {
    return DataLoss(model, version,
                    absl::StrCat("meta.json has a malformed field: ", e.what()));
  }
  return out;
}

absl::StatusOr<ModelRepository::Version> ModelRepository::Load(
    std::string_view model, int64_t version,
    std::vector<std::string>* warnings) const {
  if (absl::Status st = ValidateName("model name", model); !st.ok()) return st;
  if (version < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("version ", version, " is negative (0 = newest)"));
  }
  const std::string name(model);
  if (version > 0) return LoadVerified(name, version);
  absl::StatusOr<std::vector<int64_t>> versions = ListVersions(model);
  if (!versions.ok()) return versions.status();
  if (versions->empty()) {
    return absl::NotFoundError(absl::StrCat("model '", Sv(model), "' has no versions"));
  }
  std::vector<std::string> problems;
  for (auto it = versions->rbegin(); it != versions->rend(); ++it) {
    absl::StatusOr<Version> v = LoadVerified(name, *it);
    if (v.ok()) {
      if (warnings != nullptr) {
        for (std::string& p : problems) {
          warnings->push_back(absl::StrCat("skipped: ", p));
        }
      }
      return v;
    }
    problems.push_back(std::string(v.status().message()));
  }
  return absl::DataLossError(absl::StrCat("no version of model '", Sv(model),
                                          "' verifies: ",
                                          absl::StrJoin(problems, "; ")));
}

absl::StatusOr<std::vector<std::string>> ModelRepository::ListModels() const {
  absl::StatusOr<std::vector<std::pair<std::string, bool>>> entries =
      ListDir(root_);
  if (!entries.ok()) return entries.status();
  std::vector<std::string> out;
  for (const auto& [name, is_dir] : *entries) {
    if (is_dir && ValidateName("model name", name).ok()) out.push_back(name);
  }
  std::sort(out.begin(), out.end());
  return out;
}

absl::StatusOr<std::vector<int64_t>> ModelRepository::ListVersions(
    std::string_view model) const {
  if (absl::Status st = ValidateName("model name", model); !st.ok()) return st;
  const fs::path dir = root_ / std::string(model);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return absl::NotFoundError(absl::StrCat("unknown model '", Sv(model), "'"));
  }
  absl::StatusOr<std::vector<std::pair<std::string, bool>>> entries =
      ListDir(dir);
  if (!entries.ok()) return entries.status();
  std::vector<int64_t> out;
  for (const auto& [name, is_dir] : *entries) {
    int64_t v = 0;
    if (is_dir && ParseVersionName(name, &v)) out.push_back(v);
  }
  std::sort(out.begin(), out.end());
  return out;
}

absl::StatusOr<json> ModelRepository::ReadMeta(std::string_view model,
                                               int64_t version) const {
  absl::StatusOr<fs::path> dir = VersionDir(root_, model, version);
  if (!dir.ok()) return dir.status();
  absl::StatusOr<std::string> text = ReadWholeFile(*dir / "meta.json");
  if (!text.ok()) {
    return DataLoss(model, version, absl::StrCat("meta.json unreadable: ",
                                                 text.status().message()));
  }
  json meta = json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (meta.is_discarded()) {
    return DataLoss(model, version, "meta.json does not parse as JSON");
  }
  return meta;
}

absl::StatusOr<std::string> ModelRepository::Fingerprint(std::string_view model,
                                                         int64_t version) const {
  absl::StatusOr<fs::path> found = VersionDir(root_, model, version);
  if (!found.ok()) return found.status();
  const fs::path& dir = *found;
  absl::StatusOr<std::vector<std::pair<std::string, bool>>> entries = ListDir(dir);
  if (!entries.ok()) return entries.status();
  std::sort(entries->begin(), entries->end());
  std::string out;
  for (const auto& [name, is_dir] : *entries) {
    struct stat st {};
    if (::lstat((dir / name).c_str(), &st) != 0) {
      absl::StrAppend(&out, name, ":gone;");  // raced a change: differs anyway
      continue;
    }
    absl::StrAppend(&out, name, ":", st.st_ino, ":", st.st_size, ":",
                    st.st_mtim.tv_sec, ".", st.st_mtim.tv_nsec, ";");
  }
  return out;
}

absl::Status ModelRepository::RemoveStaleTemp(int* removed) {
  if (removed != nullptr) *removed = 0;
  absl::StatusOr<std::vector<std::string>> models = ListModels();
  if (!models.ok()) return models.status();
  for (const std::string& model : *models) {
    if (absl::Status s = RemoveStaleWorkDirs(root_ / model, {".tmp-"}, removed); !s.ok()) return s;
  }
  return absl::OkStatus();
}

}  // namespace toonstyle::store
