// Drawn characters stored once and referred to by name (issue 8), beside the
// model repository:
//
//   <root>/<name>/texture.png       the drawing (PNG, as uploaded)
//   <root>/<name>/mask.png          its silhouette (PNG, same size)
//   <root>/<name>/character.json    {"format": 1, "name", "created_at",
//                                    "width", "height",
//                                    "rest_points": 17 by 2 [[x, y], ...],
//                                    "files": {"texture.png": {"sha256",
//                                    "bytes"}, "mask.png": {...}}}
//   <root>/.tmp-<pid>-<hex>/        a write in progress, or left by a crash
//   <root>/.old-<pid>-<hex>/        a replaced or deleted character being
//                                   removed
//
// Writes are atomic: a character is written into a .tmp-* directory, every
// file and the directory are fsynced, and one rename makes it visible
// (renameat2 RENAME_NOREPLACE for a new name; RENAME_EXCHANGE swaps a
// replacement in for the old directory, which is then removed). A reader
// opens the character's directory once and reads every file relative to
// that handle, so it sees one whole version: the old one or the new one,
// never a mix. Where the file system lacks RENAME_EXCHANGE a replacement
// moves the old directory aside first, and a reader in that instant gets
// NotFound (still never half a character).
//
// What the store checks, and what it does not: names follow the store's
// rule (core/store/names.h); both images are PNGs (signature and IHDR) of
// one size; the rest pose is 17 by 2 finite numbers inside the image. It
// does not decode the images or mesh the drawing: that is core/deform, which
// itself depends on core/store, so the renderer validates a character with
// deform::CharacterFromImages and CharacterDeformer::Create before Put
// (services/renderer/character_library.h). Get verifies every file against
// the SHA-256 and byte count in character.json (DataLoss naming the file).
//
// Thread-safety: all methods are safe to call concurrently on one instance
// and from several processes on one root. Writers (Put, Delete) of one
// process are serialized by a process-wide mutex; across processes each
// commit is a single rename, and a Put racing another Put of a new name gets
// AlreadyExists. Readers take no lock.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace toonstyle::store {

// A character as stored: the encoded images and the rest pose.
struct CharacterData {
  std::string name;
  std::string texture_png;  // PNG bytes
  std::string mask_png;     // PNG bytes, same width and height
  Eigen::MatrixXd rest;     // 17 by 2 key points, image pixels (x right, y down)
};

// What List returns per character (from character.json alone).
struct CharacterInfo {
  std::string name;
  int width = 0;   // texture size, pixels
  int height = 0;
  int64_t bytes = 0;       // texture + mask + character.json
  std::string created_at;  // UTC, YYYY-MM-DDTHH:MM:SSZ
  // SHA-256 of character.json, which lists the files' hashes: changes with
  // every Put, so (name, content_hash) identifies one stored version.
  std::string content_hash;
};

// A verified character: its data and its info.
struct StoredCharacter {
  CharacterData data;
  CharacterInfo info;
};

// Width and height from a PNG's IHDR; InvalidArgument naming `field` when
// the bytes are not a PNG.
absl::StatusOr<std::pair<int, int>> PngSize(std::string_view field, std::string_view png);

class CharacterStore {
 public:
  struct Options {
    // fsync files and directories (turn off only for throwaway test data).
    bool sync = true;
    // Test hook called at "tmp_written" (all files written, before the
    // commit rename) and "committed"; empty in production.
    std::function<void(std::string_view stage)> fault_injection;
  };

  // Opens (creating if needed) the store rooted at `root`.
  static absl::StatusOr<std::unique_ptr<CharacterStore>> Open(const std::filesystem::path& root);
  static absl::StatusOr<std::unique_ptr<CharacterStore>> Open(const std::filesystem::path& root,
                                                              Options options);

  // Stores `character` under character.name. InvalidArgument naming the
  // field for a bad name, images that are not PNGs of one size, or a rest
  // pose that is not 17 by 2 finite points inside the image. An existing
  // name -> AlreadyExists unless `replace`, which swaps the new version in
  // atomically.
  absl::StatusOr<CharacterInfo> Put(const CharacterData& character, bool replace);

  // Reads and verifies a character: character.json parses and names it, and
  // each file has the listed byte count and SHA-256. NotFound for an unknown
  // name; DataLoss naming the file that is missing, short or corrupt.
  absl::StatusOr<StoredCharacter> Get(std::string_view name) const;

  // character.json of one character only (cheap: no image is read). NotFound
  // for an unknown name, DataLoss when character.json is unreadable.
  absl::StatusOr<CharacterInfo> Stat(std::string_view name) const;

  // Every character, sorted by name. One whose character.json is unreadable
  // is skipped and described in `*warnings` (if given).
  absl::StatusOr<std::vector<CharacterInfo>> List(std::vector<std::string>* warnings = nullptr) const;

  // Removes a character atomically (one rename, then the files). NotFound
  // for an unknown name.
  absl::Status Delete(std::string_view name);

  // Removes .tmp-* and .old-* directories left by crashed writers, except
  // those of writes running in this process. Call it at startup.
  absl::Status RemoveStaleTemp(int* removed = nullptr);

  const std::filesystem::path& root() const { return root_; }

 private:
  CharacterStore(std::filesystem::path root, Options options);

  const std::filesystem::path root_;  // absolute
  const Options options_;
};

}  // namespace toonstyle::store
