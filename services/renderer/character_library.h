// The renderer's stored characters (issue 8): a studio uploads a drawing
// once (PutCharacter) and renders it by name (RenderRequest.character_name).
// One object holds the store (core/store/character_store.h, at
// <data_dir>/characters) and the cache of built deformers; the RPC handlers
// only call it and map its status.
//
// Validation happens here, not in the store: core/deform (which decodes and
// meshes a drawing) depends on core/store, so the store checks only names,
// PNG headers and the rest pose's shape. Put first builds the character
// exactly as a render would (deform::CharacterFromImages, then
// CharacterDeformer::Create); anything that would fail to render is
// INVALID_ARGUMENT and nothing is stored. The deformer built there goes into
// the cache, so the first render by name is already warm.
//
// Thread-safety: all methods are safe to call concurrently (the store and
// the cache are; the library adds no state of its own). Two renders that
// miss the cache for one character at once both build it; the second insert
// wins, both renders are correct.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/deform/deformer.h"
#include "core/store/character_store.h"
#include "services/renderer/character_cache.h"
#include "toonstyle/v1/renderer.pb.h"

namespace toonstyle::service {

struct CharacterLibraryOptions {
  // The store's directory (the renderer uses <data_dir>/characters).
  std::filesystem::path root;
  // Built deformers kept (each holds a mesh and a factorization).
  int cache_entries = 4;
  // fsync writes (turn off only for throwaway test data).
  bool sync = true;
};

class CharacterLibrary {
 public:
  // Opens the store (creating the directory) and removes leftovers of
  // interrupted writes.
  static absl::StatusOr<std::unique_ptr<CharacterLibrary>> Open(
      const CharacterLibraryOptions& options);

  // Validates and stores `character` (name, texture_png, mask_png, and
  // rest_points or char_cfg_yaml). INVALID_ARGUMENT naming the field for a
  // bad name or a character that does not render; ALREADY_EXISTS when the
  // name is taken and !replace.
  absl::StatusOr<v1::CharacterInfo> Put(const v1::Character& character, bool replace);

  // The stored texture, mask and rest_points. NOT_FOUND for an unknown name,
  // DATA_LOSS naming a corrupt file.
  absl::StatusOr<v1::Character> Get(const std::string& name) const;

  // Every stored character, sorted by name (unreadable ones are skipped).
  absl::StatusOr<v1::ListCharactersResponse> List() const;

  // NOT_FOUND for an unknown name.
  absl::Status Delete(const std::string& name);

  // The deformer of a stored character, from the cache when its stored
  // version was built before, else loaded, verified and built (then cached).
  // NOT_FOUND for an unknown name (message names `character_name`).
  absl::StatusOr<std::shared_ptr<const deform::CharacterDeformer>> Resolve(
      const std::string& name);

  const DeformerCache& cache() const { return cache_; }

 private:
  CharacterLibrary(std::unique_ptr<store::CharacterStore> store, int cache_entries);

  std::unique_ptr<store::CharacterStore> store_;
  DeformerCache cache_;
};

}  // namespace toonstyle::service
