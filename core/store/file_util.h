// Small POSIX file helpers for durable writes (write + fsync) and whole-file
// reads, digests and temp names, shared by the .npy functions, the model
// repository and the character store.
//
// Durability model: a file written with WriteFileSynced has its data on disk
// when the call returns; a directory entry (create/rename) is on disk only
// after SyncDirectory on its parent. Callers order the two to make renames
// the single commit point.
//
// Thread-safety: no shared state; safe from any thread.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace toonstyle::store {

// Creates or truncates `path`, writes `bytes`, fsyncs, closes.
absl::Status WriteFileSynced(const std::filesystem::path& path,
                             std::string_view bytes);

// fsync of a directory, making creates/renames inside it durable.
absl::Status SyncDirectory(const std::filesystem::path& dir);

// The whole file; NotFound when it does not exist.
absl::StatusOr<std::string> ReadWholeFile(const std::filesystem::path& path);

// Renames directory `from` to `to` unless `to` exists: returns 0, or errno
// (EEXIST/ENOTEMPTY when `to` exists). Uses renameat2(RENAME_NOREPLACE);
// where the file system lacks it, reserves `to` with an exclusive mkdir and
// renames over the empty reservation.
int RenameNoReplace(const std::filesystem::path& from,
                    const std::filesystem::path& to);

// Entries of `dir` as (name, is_directory); NotFound if `dir` is missing.
absl::StatusOr<std::vector<std::pair<std::string, bool>>> ListDir(
    const std::filesystem::path& dir);

// Lower-case hex SHA-256 of `bytes` (what meta.json and character.json record).
std::string Sha256Hex(std::string_view bytes);

// The current time as "YYYY-MM-DDTHH:MM:SSZ".
std::string NowIso8601Utc();

// "<pid>-<16 hex digits>" from fresh entropy per call (not a seeded engine:
// a fork()ed child would inherit its parent's state and pick the same
// names): temp directory names that concurrent writers never share.
std::string RandomHex();

// A write's work directory (".tmp-*", ".old-*"): registered as in flight
// (process-wide) for the object's lifetime, so RemoveStaleWorkDirs never
// takes it, and removed with whatever it holds at the end. Register before
// creating the directory.
class ScopedWorkDir {
 public:
  explicit ScopedWorkDir(std::filesystem::path dir);
  ~ScopedWorkDir();
  ScopedWorkDir(const ScopedWorkDir&) = delete;
  ScopedWorkDir& operator=(const ScopedWorkDir&) = delete;
  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

// Removes the entries of `dir` whose names start with one of `prefixes` and
// that no ScopedWorkDir of this process holds (leftovers of crashed
// writes); adds their count to *removed (if given).
absl::Status RemoveStaleWorkDirs(const std::filesystem::path& dir, const std::vector<std::string>& prefixes,
                                 int* removed);

// `errno` as a status with a message naming `what` and `path`.
absl::Status ErrnoStatus(int err, std::string_view what,
                         const std::filesystem::path& path);

}  // namespace toonstyle::store
