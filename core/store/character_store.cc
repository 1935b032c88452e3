// CharacterStore: temp dir + fsync + one rename as the commit point (as the
// model repository), RENAME_EXCHANGE for replacements, directory-relative
// reads so that a reader never mixes two versions, sha256 per file.
#include "core/store/character_store.h"

#include <fcntl.h>
#include <stdio.h>  // renameat2
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>
#include <set>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "core/store/file_util.h"
#include "core/store/names.h"
#include "core/store/strings.h"

namespace toonstyle::store {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kFormat = 1;
constexpr int kRestRows = 17;
constexpr char kTexture[] = "texture.png";
constexpr char kMask[] = "mask.png";
constexpr char kMeta[] = "character.json";

// Process-wide, so that two instances on one root also cooperate.
std::mutex& WriteMutex() {
  static std::mutex mu;
  return mu;
}
absl::Status DataLoss(std::string_view name, std::string_view what) {
  return absl::DataLossError(absl::StrCat("character '", Sv(name), "': ", Sv(what)));
}

uint32_t BigEndian32(std::string_view b, size_t at) {
  return (uint32_t{static_cast<unsigned char>(b[at])} << 24) |
         (uint32_t{static_cast<unsigned char>(b[at + 1])} << 16) |
         (uint32_t{static_cast<unsigned char>(b[at + 2])} << 8) |
         uint32_t{static_cast<unsigned char>(b[at + 3])};
}

absl::Status ValidateCharacterData(const CharacterData& c, int* width, int* height) {
  if (absl::Status st = ValidateName("character name", c.name); !st.ok()) return st;
  absl::StatusOr<std::pair<int, int>> tex = PngSize("texture_png", c.texture_png);
  if (!tex.ok()) return tex.status();
  absl::StatusOr<std::pair<int, int>> mask = PngSize("mask_png", c.mask_png);
  if (!mask.ok()) return mask.status();
  if (*tex != *mask) {
    return absl::InvalidArgumentError(absl::StrCat(
        "mask_png is ", mask->first, " x ", mask->second, ", texture_png is ", tex->first, " x ",
        tex->second, " (they must match)"));
  }
  if (c.rest.rows() != kRestRows || c.rest.cols() != 2) {
    return absl::InvalidArgumentError(absl::StrCat("rest_points: 17 by 2 key points needed, got ",
                                                   c.rest.rows(), " by ", c.rest.cols()));
  }
  for (int j = 0; j < kRestRows; ++j) {
    const double x = c.rest(j, 0), y = c.rest(j, 1);
    if (!std::isfinite(x) || !std::isfinite(y) || x < 0 || y < 0 || x > tex->first ||
        y > tex->second) {
      return absl::InvalidArgumentError(absl::StrCat("rest_points: key point ", j, " (", x, ", ",
                                                     y, ") is not inside the ", tex->first, " x ",
                                                     tex->second, " image"));
    }
  }
  *width = tex->first;
  *height = tex->second;
  return absl::OkStatus();
}

// Open descriptors of one character directory's files. Opening them all
// first pins one version: a file stays readable through its descriptor
// even after a replacement or delete unlinks it.
struct OpenFiles {
  int fds[3] = {-1, -1, -1};  // character.json, texture.png, mask.png
  ~OpenFiles() {
    for (int fd : fds) {
      if (fd >= 0) ::close(fd);
    }
  }
};

// The whole file behind `fd`; errno on failure.
int ReadFd(int fd, std::string* out) {
  out->clear();
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n == 0) return 0;
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    out->append(buf, static_cast<size_t>(n));
  }
}

// character.json -> info (all but bytes of the images) and rest pose.
absl::Status ParseMeta(std::string_view name, const std::string& text, CharacterInfo* info,
                       Eigen::MatrixXd* rest, json* files) {
  const json meta = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (meta.is_discarded() || !meta.is_object()) {
    return DataLoss(name, "character.json does not parse as a JSON object");
  }
  try {
    if (meta.value("format", 0) != kFormat) {
      return DataLoss(name, absl::StrCat("character.json has format ", meta.value("format", 0),
                                         ", this build reads ", kFormat));
    }
    if (meta.at("name").get<std::string>() != name) {
      return DataLoss(name, "character.json names another character (copied?)");
    }
    info->name = std::string(name);
    info->width = meta.at("width").get<int>();
    info->height = meta.at("height").get<int>();
    info->created_at = meta.at("created_at").get<std::string>();
    info->content_hash = Sha256Hex(text);
    const auto points = meta.at("rest_points").get<std::vector<std::vector<double>>>();
    if (points.size() != kRestRows) {
      return DataLoss(name, absl::StrCat("character.json has ", points.size(),
                                         " rest points, 17 expected"));
    }
    rest->resize(kRestRows, 2);
    for (int j = 0; j < kRestRows; ++j) {
      if (points[j].size() != 2) {
        return DataLoss(name, absl::StrCat("character.json rest point ", j, " is not [x, y]"));
      }
      (*rest)(j, 0) = points[j][0];
      (*rest)(j, 1) = points[j][1];
    }
    *files = meta.at("files");
    info->bytes = static_cast<int64_t>(text.size());
    for (const char* f : {kTexture, kMask}) {
      info->bytes += files->at(f).at("bytes").get<int64_t>();
      (void)files->at(f).at("sha256").get<std::string>();
    }
  } catch (const json::exception& e) {
    return DataLoss(name, absl::StrCat("character.json has a malformed field: ", e.what()));
  }
  return absl::OkStatus();
}

// Swaps two directory entries atomically; 0 or errno (EINVAL / ENOSYS where
// the file system or kernel lacks RENAME_EXCHANGE).
int RenameExchange(const fs::path& a, const fs::path& b) {
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0) return 0;
  return errno;
}

bool SameInode(int dirfd, const fs::path& path) {
  struct stat a{}, b{};
  return ::fstat(dirfd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev &&
         a.st_ino == b.st_ino;
}

}  // namespace

absl::StatusOr<std::pair<int, int>> PngSize(std::string_view field, std::string_view png) {
  static constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
  // Signature (8), IHDR length (4) and type (4), width (4), height (4).
  if (png.size() < 24 || png.substr(0, 8) != std::string_view(kSignature, 8) ||
      png.substr(12, 4) != "IHDR") {
    return absl::InvalidArgumentError(
        absl::StrCat(Sv(field), ": not a PNG (", png.size(), " bytes, no PNG signature and IHDR)"));
  }
  const uint32_t w = BigEndian32(png, 16), h = BigEndian32(png, 20);
  if (w == 0 || h == 0 || w > (1u << 20) || h > (1u << 20)) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sv(field), ": PNG header says ", w, " x ", h, " pixels"));
  }
  return std::make_pair(static_cast<int>(w), static_cast<int>(h));
}

CharacterStore::CharacterStore(fs::path root, Options options)
    : root_(std::move(root)), options_(std::move(options)) {}

absl::StatusOr<std::unique_ptr<CharacterStore>> CharacterStore::Open(const fs::path& root) {
  return Open(root, Options{});
}

absl::StatusOr<std::unique_ptr<CharacterStore>> CharacterStore::Open(const fs::path& root,
                                                                     Options options) {
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec) return ErrnoStatus(ec.value(), "cannot create character store root", root);
  if (!fs::is_directory(root, ec)) {
    return absl::FailedPreconditionError(
        absl::StrCat("character store root '", root.string(), "' is not a directory"));
  }
  fs::path abs = fs::absolute(root, ec);
  if (ec) abs = root;
  return std::unique_ptr<CharacterStore>(
      new CharacterStore(abs.lexically_normal(), std::move(options)));
}

absl::StatusOr<CharacterInfo> CharacterStore::Put(const CharacterData& c, bool replace) {
  int width = 0, height = 0;
  if (absl::Status st = ValidateCharacterData(c, &width, &height); !st.ok()) return st;
  auto write = [&](const fs::path& p, std::string_view bytes) {
    if (options_.sync) return WriteFileSynced(p, bytes);
    std::FILE* f = std::fopen(p.c_str(), "wb");
    if (f == nullptr) return ErrnoStatus(errno, "cannot create", p);
    const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    return std::fclose(f) == 0 && ok ? absl::OkStatus() : ErrnoStatus(errno, "cannot write", p);
  };
  auto hook = [&](std::string_view stage) {
    if (options_.fault_injection) options_.fault_injection(stage);
  };

  ScopedWorkDir tmp(root_ / absl::StrCat(".tmp-", RandomHex()));
  if (::mkdir(tmp.path().c_str(), 0755) != 0) {
    return ErrnoStatus(errno, "cannot create temp dir", tmp.path());
  }
  json meta = {{"format", kFormat}, {"name", c.name},   {"created_at", NowIso8601Utc()},
               {"width", width},    {"height", height}, {"rest_points", json::array()}};
  for (int j = 0; j < kRestRows; ++j) meta["rest_points"].push_back({c.rest(j, 0), c.rest(j, 1)});
  meta["files"] = json::object();
  for (const auto& [file, bytes] : {std::pair<const char*, const std::string*>{kTexture, &c.texture_png},
                                    {kMask, &c.mask_png}}) {
    if (absl::Status st = write(tmp.path() / file, *bytes); !st.ok()) return st;
    meta["files"][file] = {{"sha256", Sha256Hex(*bytes)}, {"bytes", bytes->size()}};
  }
  const std::string meta_text = meta.dump(2) + "\n";
  if (absl::Status st = write(tmp.path() / kMeta, meta_text); !st.ok()) return st;
  if (options_.sync) {
    if (absl::Status st = SyncDirectory(tmp.path()); !st.ok()) return st;
  }
  hook("tmp_written");

  const fs::path target = root_ / c.name;
  std::lock_guard<std::mutex> lock(WriteMutex());
  int err = RenameNoReplace(tmp.path(), target);
  if ((err == EEXIST || err == ENOTEMPTY) && !replace) {
    return absl::AlreadyExistsError(absl::StrCat("character '", c.name,
                                                 "' exists (replace it with replace=true)"));
  }
  if (err == EEXIST || err == ENOTEMPTY) {
    // tmp now holds the old version; ScopedWorkDir removes it.
    err = RenameExchange(tmp.path(), target);
    if (err == EINVAL || err == ENOSYS || err == ENOTSUP) {
      // No RENAME_EXCHANGE here: move the old one aside, then commit.
      ScopedWorkDir old(root_ / absl::StrCat(".old-", RandomHex()));
      if (::rename(target.c_str(), old.path().c_str()) != 0 && errno != ENOENT) {
        return ErrnoStatus(errno, "cannot move the replaced character aside", target);
      }
      err = RenameNoReplace(tmp.path(), target);
    } else if (err == ENOENT) {  // deleted by another process meanwhile
      err = RenameNoReplace(tmp.path(), target);
    }
  }
  if (err == EEXIST || err == ENOTEMPTY) {
    return absl::AbortedError(
        absl::StrCat("character '", c.name, "' was written by another process at the same time"));
  }
  if (err != 0) return ErrnoStatus(err, "cannot commit character to", target);
  if (options_.sync) {
    if (absl::Status st = SyncDirectory(root_); !st.ok()) return st;
  }
  hook("committed");
  CharacterInfo info;
  info.name = c.name;
  info.width = width;
  info.height = height;
  info.created_at = meta["created_at"].get<std::string>();
  info.bytes = static_cast<int64_t>(c.texture_png.size() + c.mask_png.size() + meta_text.size());
  info.content_hash = Sha256Hex(meta_text);
  return info;
}

absl::StatusOr<StoredCharacter> CharacterStore::Get(std::string_view name) const {
  if (absl::Status st = ValidateName("character name", name); !st.ok()) return st;
  const fs::path dir = root_ / std::string(name);
  static constexpr const char* kFiles[3] = {kMeta, kTexture, kMask};
  // A replacement or delete between opening the directory and opening its
  // files shows as ENOENT in a directory no longer at `dir`: start again.
  OpenFiles files;
  for (int attempt = 0;; ++attempt) {
    const int dirfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dirfd < 0) {
      if (errno == ENOENT) {
        return absl::NotFoundError(absl::StrCat("unknown character '", Sv(name), "'"));
      }
      return ErrnoStatus(errno, "cannot open character", dir);
    }
    int missing = -1, err = 0;
    for (int i = 0; i < 3; ++i) {
      if (files.fds[i] >= 0) ::close(files.fds[i]);
      files.fds[i] = ::openat(dirfd, kFiles[i], O_RDONLY | O_CLOEXEC);
      if (files.fds[i] < 0 && missing < 0) {
        missing = i;
        err = errno;
      }
    }
    const bool moved = missing >= 0 && err == ENOENT && !SameInode(dirfd, dir);
    ::close(dirfd);
    if (missing < 0) break;
    if (!moved) {
      return DataLoss(name, absl::StrCat(kFiles[missing],
                                         " is missing or unreadable: ", std::strerror(err)));
    }
    if (attempt >= 100) {
      return absl::AbortedError(
          absl::StrCat("character '", Sv(name), "' kept changing while being read"));
    }
  }
  StoredCharacter out;
  std::string meta_text;
  std::string* const dest[3] = {&meta_text, &out.data.texture_png, &out.data.mask_png};
  for (int i = 0; i < 3; ++i) {
    if (const int err = ReadFd(files.fds[i], dest[i]); err != 0) {
      return DataLoss(name, absl::StrCat(kFiles[i], " is unreadable: ", std::strerror(err)));
    }
  }
  json listed;
  if (absl::Status st = ParseMeta(name, meta_text, &out.info, &out.data.rest, &listed); !st.ok()) {
    return st;
  }
  out.data.name = std::string(name);
  for (int i = 1; i < 3; ++i) {
    const std::string& bytes = *dest[i];
    const auto want_bytes = listed[kFiles[i]]["bytes"].get<uint64_t>();
    if (bytes.size() != want_bytes) {
      return DataLoss(name, absl::StrCat(kFiles[i], " has ", bytes.size(),
                                         " bytes, character.json says ", want_bytes));
    }
    const std::string want_sha = listed[kFiles[i]]["sha256"].get<std::string>();
    if (const std::string sha = Sha256Hex(bytes); sha != want_sha) {
      return DataLoss(name, absl::StrCat(kFiles[i], " sha256 mismatch: character.json says ",
                                         want_sha, ", file has ", sha));
    }
  }
  absl::StatusOr<std::pair<int, int>> size = PngSize(kTexture, out.data.texture_png);
  if (!size.ok() || size->first != out.info.width || size->second != out.info.height) {
    return DataLoss(name, "texture.png's size differs from character.json's width/height");
  }
  return out;
}

absl::StatusOr<CharacterInfo> CharacterStore::Stat(std::string_view name) const {
  if (absl::Status st = ValidateName("character name", name); !st.ok()) return st;
  const fs::path dir = root_ / std::string(name);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return absl::NotFoundError(absl::StrCat("unknown character '", Sv(name), "'"));
  }
  absl::StatusOr<std::string> text = ReadWholeFile(dir / kMeta);
  if (!text.ok()) {
    if (text.status().code() == absl::StatusCode::kNotFound && !fs::exists(dir, ec)) {
      return absl::NotFoundError(absl::StrCat("unknown character '", Sv(name), "'"));
    }
    return DataLoss(name, absl::StrCat("character.json unreadable: ", text.status().message()));
  }
  CharacterInfo info;
  Eigen::MatrixXd rest;
  json files;
  if (absl::Status st = ParseMeta(name, *text, &info, &rest, &files); !st.ok()) return st;
  return info;
}

absl::StatusOr<std::vector<CharacterInfo>> CharacterStore::List(
    std::vector<std::string>* warnings) const {
  absl::StatusOr<std::vector<std::pair<std::string, bool>>> entries = ListDir(root_);
  if (!entries.ok()) return entries.status();
  std::vector<CharacterInfo> out;
  for (const auto& [name, is_dir] : *entries) {
    if (!is_dir || !ValidateName("character name", name).ok()) continue;
    absl::StatusOr<CharacterInfo> info = Stat(name);
    if (info.ok()) {
      out.push_back(*std::move(info));
    } else if (info.status().code() != absl::StatusCode::kNotFound && warnings != nullptr) {
      warnings->push_back(std::string(info.status().message()));  // NotFound: deleted meanwhile
    }
  }
  std::sort(out.begin(), out.end(),
            [](const CharacterInfo& a, const CharacterInfo& b) { return a.name < b.name; });
  return out;
}

absl::Status CharacterStore::Delete(std::string_view name) {
  if (absl::Status st = ValidateName("character name", name); !st.ok()) return st;
  const fs::path target = root_ / std::string(name);
  std::lock_guard<std::mutex> lock(WriteMutex());
  ScopedWorkDir old(root_ / absl::StrCat(".old-", RandomHex()));
  if (::rename(target.c_str(), old.path().c_str()) != 0) {
    if (errno == ENOENT) {
      return absl::NotFoundError(absl::StrCat("unknown character '", Sv(name), "'"));
    }
    return ErrnoStatus(errno, "cannot delete character", target);
  }
  if (options_.sync) return SyncDirectory(root_);
  return absl::OkStatus();
}

absl::Status CharacterStore::RemoveStaleTemp(int* removed) {
  if (removed != nullptr) *removed = 0;
  return RemoveStaleWorkDirs(root_, {".tmp-", ".old-"}, removed);
}

}  // namespace toonstyle::store
