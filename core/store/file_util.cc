// POSIX implementation: the standard library has no fsync.
#include "core/store/file_util.h"

#include <fcntl.h>
#include <stdio.h>  // renameat2
#include <sys/stat.h>
#include <unistd.h>

#include <openssl/evp.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <mutex>
#include <random>
#include <set>

#include "absl/strings/str_cat.h"
#include "core/store/strings.h"

namespace toonstyle::store {

absl::Status ErrnoStatus(int err, std::string_view what,
                         const std::filesystem::path& path) {
  const std::string msg =
      absl::StrCat(Sv(what), " '", path.string(), "': ", std::strerror(err));
  switch (err) {
    case ENOENT:
      return absl::NotFoundError(msg);
    case EEXIST:
    case ENOTEMPTY:
      return absl::AlreadyExistsError(msg);
    case EACCES:
    case EPERM:
    case EROFS:
      return absl::PermissionDeniedError(msg);
    case ENOSPC:
    case EDQUOT:
      return absl::ResourceExhaustedError(msg);
    default:
      return absl::InternalError(msg);
  }
}

absl::Status WriteFileSynced(const std::filesystem::path& path,
                             std::string_view bytes) {
  const int fd =
      ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return ErrnoStatus(errno, "cannot create", path);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return ErrnoStatus(err, "cannot write", path);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    return ErrnoStatus(err, "cannot fsync", path);
  }
  if (::close(fd) != 0) return ErrnoStatus(errno, "cannot close", path);
  return absl::OkStatus();
}

absl::Status SyncDirectory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return ErrnoStatus(errno, "cannot open directory", dir);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // Some file systems refuse fsync on directories; their renames are then
  // as durable as they can be made, which is not an error of ours.
  if (rc != 0 && err != EINVAL && err != ENOTSUP) {
    return ErrnoStatus(err, "cannot fsync directory", dir);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReadWholeFile(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return ErrnoStatus(errno, "cannot open", path);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return ErrnoStatus(err, "cannot stat", path);
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    return absl::InvalidArgumentError(
        absl::StrCat("'", path.string(), "' is a directory, not a file"));
  }
  std::string out;
  out.reserve(static_cast<size_t>(st.st_size));
  char buf[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return ErrnoStatus(err, "cannot read", path);
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return out;
}

int RenameNoReplace(const std::filesystem::path& from,
                    const std::filesystem::path& to) {
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(),
                  RENAME_NOREPLACE) == 0) {
    return 0;
  }
  if (errno != EINVAL && errno != ENOSYS) return errno;
  if (::mkdir(to.c_str(), 0755) != 0) return errno;
  return ::rename(from.c_str(), to.c_str()) == 0 ? 0 : errno;
}

absl::StatusOr<std::vector<std::pair<std::string, bool>>> ListDir(
    const std::filesystem::path& dir) {
  std::error_code ec;
  std::vector<std::pair<std::string, bool>> out;
  std::filesystem::directory_iterator it(dir, ec);
  if (ec) return ErrnoStatus(ec.value(), "cannot list", dir);
  for (; it != std::filesystem::directory_iterator(); it.increment(ec)) {
    if (ec) return ErrnoStatus(ec.value(), "cannot list", dir);
    std::error_code ec2;
    out.emplace_back(it->path().filename().string(), it->is_directory(ec2));
  }
  if (ec) return ErrnoStatus(ec.value(), "cannot list", dir);
  return out;
}

std::string Sha256Hex(std::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest, &len, EVP_sha256(), nullptr);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < len; ++i) {
    out.push_back(kHex[digest[i] >> 4]);
    out.push_back(kHex[digest[i] & 0xf]);
  }
  return out;
}

std::string NowIso8601Utc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string RandomHex() {
  std::random_device rd;
  const uint64_t r = (uint64_t{rd()} << 32) ^ rd();
  return absl::StrCat(::getpid(), "-", absl::Hex(r, absl::kZeroPad16));
}

namespace {
std::mutex& InFlightMutex() {
  static std::mutex mu;
  return mu;
}
std::set<std::filesystem::path>& InFlight() {  // guarded by InFlightMutex()
  static std::set<std::filesystem::path> s;
  return s;
}
}  // namespace

ScopedWorkDir::ScopedWorkDir(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::lock_guard<std::mutex> lock(InFlightMutex());
  InFlight().insert(dir_);
}

ScopedWorkDir::~ScopedWorkDir() {
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
  std::lock_guard<std::mutex> lock(InFlightMutex());
  InFlight().erase(dir_);
}

absl::Status RemoveStaleWorkDirs(const std::filesystem::path& dir, const std::vector<std::string>& prefixes,
                                 int* removed) {
  absl::StatusOr<std::vector<std::pair<std::string, bool>>> entries = ListDir(dir);
  if (!entries.ok()) return entries.status();
  std::lock_guard<std::mutex> lock(InFlightMutex());
  for (const auto& [name, is_dir] : *entries) {
    const std::filesystem::path p = dir / name;
    const bool work = std::any_of(prefixes.begin(), prefixes.end(),
                                  [&](const std::string& pre) { return name.starts_with(pre); });
    if (!work || InFlight().count(p) > 0) continue;
    std::error_code ec;
    std::filesystem::remove_all(p, ec);
    if (ec) return ErrnoStatus(ec.value(), "cannot remove stale temp", p);
    if (removed != nullptr) ++*removed;
  }
  return absl::OkStatus();
}

}  // namespace toonstyle::store
