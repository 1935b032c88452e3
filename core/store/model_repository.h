// A versioned repository of trained models on disk, after TensorFlow
// Serving's <model>/<version>/ layout:
//
//   <root>/<model>/<version>/meta.json     (version = 1, 2, 3, ...)
//   <root>/<model>/<version>/<name>.npy    (one per matrix, '<f8' C order)
//   <root>/<model>/.tmp-<random>/          (a write in progress or crashed)
//
// A version is written into a temp directory, every file and the directory
// are fsynced, and one rename makes it visible: a reader sees a version
// whole or not at all, and a crash mid-write leaves only a .tmp-* directory
// (removed by RemoveStaleTemp). meta.json holds the caller's fields plus
//   "model": <name>, "version": <n>, "created_at": "YYYY-MM-DDTHH:MM:SSZ",
//   "files": {"<name>.npy": {"sha256": <hex>, "shape": [r, c], "bytes": n}}
// and Load verifies every file against it. See core/store/README.md.
//
// For NNSF (nnsf.md section 2) a model stores e.g. "W" (r by k) and one
// "V_<character>" (k by d) per character, with the affine shift in meta.
//
// Thread-safety: all methods are safe to call concurrently on one instance.
// Writers in one process are serialized by a process-wide mutex while they
// pick a number; across processes a rename that refuses to replace an
// existing version makes a loser retry with the next number. Readers need no
// lock: versions appear atomically and are never modified.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace toonstyle::store {

class ModelRepository {
 public:
  struct Options {
    // Test hook, called at each stage of WriteVersion: "tmp_created",
    // "file_written:<name>.npy", "meta_written", "before_rename", "renamed".
    // A crash test _exit()s from it; empty in production.
    std::function<void(std::string_view stage)> fault_injection;
    // fsync files and directories (turn off only for throwaway test data).
    bool sync = true;
  };

  struct Version {
    std::string model;
    int64_t version = 0;
    nlohmann::json meta;  // meta.json as stored, including "files"
    std::map<std::string, Eigen::MatrixXd> matrices;  // by name, no ".npy"
  };

  // Opens (creating if needed) the repository rooted at `root`.
  static absl::StatusOr<std::unique_ptr<ModelRepository>> Open(
      const std::filesystem::path& root);
  static absl::StatusOr<std::unique_ptr<ModelRepository>> Open(
      const std::filesystem::path& root, Options options);

  // Writes a new version (1 + the newest, starting at 1) and returns its
  // number. `meta` must be a JSON object (or null); its "model", "version",
  // "created_at" and "files" keys are replaced. Matrix names follow the
  // model-name rule (core/store/names.h). InvalidArgument for bad names.
  absl::StatusOr<int64_t> WriteVersion(
      std::string_view model, const nlohmann::json& meta,
      const std::map<std::string, Eigen::MatrixXd>& matrices);

  // Loads and verifies a version: meta.json parses and names this model and
  // version, and every listed file exists with the listed sha256, byte count
  // and shape. version 0 = the newest version that verifies; newer corrupt
  // ones are skipped and described in `*warnings` (if given). An explicit
  // version that fails verification -> DataLoss naming the file and what is
  // wrong. Unknown model or version -> NotFound.
  absl::StatusOr<Version> Load(std::string_view model, int64_t version = 0,
                               std::vector<std::string>* warnings = nullptr)
      const;

  // Models with at least a directory under root, sorted.
  absl::StatusOr<std::vector<std::string>> ListModels() const;

  // Committed versions, ascending (all-digit directory names; .tmp-* never).
  absl::StatusOr<std::vector<int64_t>> ListVersions(std::string_view model)
      const;

  // meta.json of one version; verifies only that it parses (DataLoss else).
  absl::StatusOr<nlohmann::json> ReadMeta(std::string_view model,
                                          int64_t version) const;

  // What the version's files look like without reading them: every entry's
  // name, inode, byte count and modification time (ns), sorted by name. A
  // changed, replaced, added or removed file changes it, so a caller can
  // remember a verdict on a version (e.g. refused) until then. NotFound for
  // an unknown version.
  absl::StatusOr<std::string> Fingerprint(std::string_view model,
                                          int64_t version) const;

  // Removes .tmp-* directories left by crashed writers, except those being
  // written right now by this process. Call it at startup: another process's
  // in-flight write cannot be told apart from a crashed one.
  absl::Status RemoveStaleTemp(int* removed = nullptr);

  const std::filesystem::path& root() const { return root_; }

 private:
  ModelRepository(std::filesystem::path root, Options options);
  absl::StatusOr<Version> LoadVerified(const std::string& model,
                                       int64_t version) const;

  const std::filesystem::path root_;  // absolute
  const Options options_;
};

}  // namespace toonstyle::store
