#include "services/renderer/character_library.h"

#include <vector>

#include "absl/strings/str_cat.h"
#include "core/deform/character.h"
#include "core/store/names.h"
#include "services/common/limits.h"

namespace toonstyle::service {
namespace {

// The store's InvalidArgument messages name the Character field
// ("texture_png: ..."); on the wire it is a field of `character`.
absl::Status InCharacter(const absl::Status& st) {
  if (st.code() != absl::StatusCode::kInvalidArgument) return st;
  return absl::InvalidArgumentError(absl::StrCat("character.", st.message()));
}

v1::CharacterInfo ToProto(const store::CharacterInfo& info) {
  v1::CharacterInfo out;
  out.set_name(info.name);
  out.set_width(info.width);
  out.set_height(info.height);
  out.set_bytes(info.bytes);
  out.set_created_at(info.created_at);
  return out;
}

std::vector<double> RestVector(const Eigen::MatrixXd& rest) {
  std::vector<double> out;
  for (int j = 0; j < rest.rows(); ++j) {
    out.push_back(rest(j, 0));
    out.push_back(rest(j, 1));
  }
  return out;
}

}  // namespace

CharacterLibrary::CharacterLibrary(std::unique_ptr<store::CharacterStore> store,
                                   int cache_entries)
    : store_(std::move(store)), cache_(cache_entries) {}

absl::StatusOr<std::unique_ptr<CharacterLibrary>> CharacterLibrary::Open(
    const CharacterLibraryOptions& options) {
  store::CharacterStore::Options so;
  so.sync = options.sync;
  absl::StatusOr<std::unique_ptr<store::CharacterStore>> store =
      store::CharacterStore::Open(options.root, std::move(so));
  if (!store.ok()) return store.status();
  if (absl::Status st = (*store)->RemoveStaleTemp(); !st.ok()) return st;
  return std::unique_ptr<CharacterLibrary>(
      new CharacterLibrary(*std::move(store), options.cache_entries));
}

absl::StatusOr<v1::CharacterInfo> CharacterLibrary::Put(const v1::Character& proto,
                                                        bool replace) {
  // The name first: a bad one needs no 100 ms of meshing to be refused.
  if (absl::Status st = store::ValidateName("character.name", proto.name()); !st.ok()) return st;
  // The declared sizes before decoding (core/deform's own limit).
  for (auto [field, bytes] : {std::pair{"character.texture_png", &proto.texture_png()},
                              std::pair{"character.mask_png", &proto.mask_png()}}) {
    if (auto st = CheckEncodedImageSize(field, *bytes, deform::kMaxCharacterSide, ""); !st.ok()) {
      return st;
    }
  }
  const std::vector<double> rest(proto.rest_points().begin(), proto.rest_points().end());
  absl::StatusOr<deform::Character> c = deform::CharacterFromImages(
      proto.name(), proto.texture_png(), proto.mask_png(), rest, proto.char_cfg_yaml());
  if (!c.ok()) return absl::InvalidArgumentError(absl::StrCat("character: ", c.status().message()));
  absl::StatusOr<deform::CharacterDeformer> d = deform::CharacterDeformer::Create(*c);
  if (!d.ok()) return absl::InvalidArgumentError(absl::StrCat("character: ", d.status().message()));

  store::CharacterData data{proto.name(), proto.texture_png(), proto.mask_png(), c->rest};
  absl::StatusOr<store::CharacterInfo> info = store_->Put(data, replace);
  if (!info.ok()) return InCharacter(info.status());
  cache_.Put(info->name, info->content_hash,
             std::make_shared<const deform::CharacterDeformer>(*std::move(d)));
  return ToProto(*info);
}

absl::StatusOr<v1::Character> CharacterLibrary::Get(const std::string& name) const {
  absl::StatusOr<store::StoredCharacter> stored = store_->Get(name);
  if (!stored.ok()) return stored.status();
  v1::Character out;
  out.set_name(stored->data.name);
  out.set_texture_png(std::move(stored->data.texture_png));
  out.set_mask_png(std::move(stored->data.mask_png));
  for (double v : RestVector(stored->data.rest)) out.add_rest_points(v);
  return out;
}

absl::StatusOr<v1::ListCharactersResponse> CharacterLibrary::List() const {
  absl::StatusOr<std::vector<store::CharacterInfo>> infos = store_->List();
  if (!infos.ok()) return infos.status();
  v1::ListCharactersResponse out;
  for (const store::CharacterInfo& info : *infos) *out.add_characters() = ToProto(info);
  return out;
}

absl::Status CharacterLibrary::Delete(const std::string& name) {
  absl::Status st = store_->Delete(name);
  if (st.ok()) cache_.Erase(name);
  return st;
}

absl::StatusOr<std::shared_ptr<const deform::CharacterDeformer>> CharacterLibrary::Resolve(
    const std::string& name) {
  auto named = [&](const absl::Status& st) {
    return absl::Status(st.code(), absl::StrCat("character_name: ", st.message()));
  };
  // character.json alone tells the version; the images are read on a miss.
  absl::StatusOr<store::CharacterInfo> info = store_->Stat(name);
  if (!info.ok()) return named(info.status());
  if (auto hit = cache_.Get(name, info->content_hash)) return hit;
  absl::StatusOr<store::StoredCharacter> stored = store_->Get(name);
  if (!stored.ok()) return named(stored.status());
  // It validated when it was put; failing now means the files changed.
  absl::StatusOr<deform::Character> c =
      deform::CharacterFromImages(name, stored->data.texture_png, stored->data.mask_png,
                                  RestVector(stored->data.rest), "");
  if (!c.ok()) {
    return absl::DataLossError(absl::StrCat("stored character '", name,
                                            "' no longer validates: ", c.status().message()));
  }
  absl::StatusOr<deform::CharacterDeformer> d = deform::CharacterDeformer::Create(*c);
  if (!d.ok()) {
    return absl::DataLossError(absl::StrCat("stored character '", name,
                                            "' no longer builds: ", d.status().message()));
  }
  auto deformer = std::make_shared<const deform::CharacterDeformer>(*std::move(d));
  cache_.Put(name, stored->info.content_hash, deformer);
  return deformer;
}

}  // namespace toonstyle::service
