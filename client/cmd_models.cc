// `toonstyle models ...`, `toonstyle translate`, `toonstyle encode`.
#include <fstream>
#include <iostream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/commands.h"

namespace toonstyle::cli {
namespace {

constexpr char kModelsUsage[] =
    "usage: toonstyle models list\n"
    "       toonstyle models show NAME [--version V]\n";

constexpr char kTranslateUsage[] =
    "usage: toonstyle translate --model M --source FILE.json --from CHAR\n"
    "                           --to CHAR -o OUT.json [flags]\n"
    "Re-styles a clip: the source's motion in the target character's style,\n"
    "as the model was trained to translate (models show NAME: mode and\n"
    "transfer). The project's default (mode aligned, transfer\n"
    "residual_moments) moves each feature's mean and spread by the two\n"
    "characters' offsets and adds the mean-free change of the NNSF codes\n"
    "(X_src + U_src (V_tgt - V_src), smoothed over 0.1 s); --mode paper gives\n"
    "the paper's code swap X~ = U_src V_tgt. Every result is re-posed on the\n"
    "target's bone lengths, with the source's feet on the ground where it\n"
    "had them, in the target's proportions.\n"
    "  --version V           model version (default: latest)\n"
    "  --encode-iter N       encoding iterations (default: the model's)\n"
    "  --template-out PATH   also write the result in template space\n";

constexpr char kEncodeUsage[] =
    "usage: toonstyle encode --model M --sequence FILE.json --character C\n"
    "                        -o CODES.csv [--version V] [--encode-iter N]\n"
    "Writes the clip's codes U (#frames by rank) as CSV.\n";

void PrintVersion(const v1::ModelVersion& v) {
  if (!v.refused().empty()) {
    std::cout << "  version " << v.version() << "  REFUSED: " << v.refused() << "\n";
    return;
  }
  std::cout << "  version " << v.version() << "  mode " << v.mode() << "  rank "
            << v.rank() << "  characters [" << absl::StrJoin(v.characters(), ", ")
            << "]  classes [" << absl::StrJoin(v.motion_classes(), ", ")
            << "]\n";
}

}  // namespace

int RunModels(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  spec.value_flags = {"version"};
  int code = 0;
  auto args = ParseOrExit("models", raw, spec, kModelsUsage, &code);
  if (!args) return code;
  const auto& pos = args->positional();
  ModelClient model(ep.model, ep.timeout_s, ep.security);
  if (pos.size() == 1 && pos[0] == "list") {
    auto r = model.ListModels();
    if (!r.ok()) return Fail("models list", r.status());
    if (r->models_size() == 0) std::cout << "no models\n";
    for (const auto& m : r->models()) {
      std::cout << m.name() << ": " << m.versions_size() << " versions\n";
      for (const auto& v : m.versions()) PrintVersion(v);
    }
    return 0;
  }
  if (pos.size() == 2 && pos[0] == "show") {
    auto version = args->GetInt("version", 0);
    if (!version.ok()) return UsageError("models show", version.status(), kModelsUsage);
    auto r = model.GetModel(pos[1], *version);
    if (!r.ok()) return Fail("models show", r.status());
    std::cout << r->name() << "\n";
    PrintVersion(r->version());
    if (!r->version().meta_json().empty()) {
      std::cout << r->version().meta_json() << "\n";
    }
    return 0;
  }
  return UsageError("models", absl::InvalidArgumentError("bad arguments"),
                    kModelsUsage);
}

int RunTranslate(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  spec.value_flags = {"model", "version", "source", "from", "to", "out",
                      "template-out", "encode-iter"};
  int code = 0;
  auto args = ParseOrExit("translate", raw, spec, kTranslateUsage, &code);
  if (!args) return code;
  for (const char* f : {"model", "source", "to", "out"}) {
    if (!args->Get(f)) {
      return UsageError("translate", absl::InvalidArgumentError(absl::StrCat(
                                         "missing --", f)),
                        kTranslateUsage);
    }
  }
  auto version = args->GetInt("version", 0);
  auto iters = args->GetInt("encode-iter", 0);
  if (!version.ok()) return UsageError("translate", version.status(), kTranslateUsage);
  if (!iters.ok()) return UsageError("translate", iters.status(), kTranslateUsage);
  auto source = LoadSequenceProto(*args->Get("source"));
  if (!source.ok()) return Fail("translate", source.status());
  v1::TranslateRequest request;
  request.set_model(*args->Get("model"));
  request.set_version(*version);
  *request.mutable_source() = std::move(*source);
  request.set_source_character(args->GetOr("from", ""));
  request.set_target_character(*args->Get("to"));
  request.set_encode_iter(static_cast<int>(*iters));
  ModelClient model(ep.model, ep.timeout_s, ep.security);
  auto r = model.Translate(request);
  if (!r.ok()) return Fail("translate", r.status());
  if (auto st = SaveSequenceProto(*args->Get("out"), r->sequence()); !st.ok()) {
    return Fail("translate", st);
  }
  if (auto t = args->Get("template-out")) {
    if (auto st = SaveSequenceProto(*t, r->template_sequence()); !st.ok()) {
      return Fail("translate", st);
    }
  }
  std::cout << "wrote " << *args->Get("out") << ": "
            << r->sequence().num_frames() << " frames as '"
            << r->sequence().character() << "', encode objective "
            << r->encode_objective() << "\n";
  return 0;
}

int RunEncode(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  spec.value_flags = {"model", "version", "sequence", "character", "out",
                      "encode-iter"};
  int code = 0;
  auto args = ParseOrExit("encode", raw, spec, kEncodeUsage, &code);
  if (!args) return code;
  for (const char* f : {"model", "sequence", "out"}) {
    if (!args->Get(f)) {
      return UsageError("encode", absl::InvalidArgumentError(absl::StrCat(
                                      "missing --", f)),
                        kEncodeUsage);
    }
  }
  auto version = args->GetInt("version", 0);
  auto iters = args->GetInt("encode-iter", 0);
  if (!version.ok()) return UsageError("encode", version.status(), kEncodeUsage);
  if (!iters.ok()) return UsageError("encode", iters.status(), kEncodeUsage);
  auto seq = LoadSequenceProto(*args->Get("sequence"));
  if (!seq.ok()) return Fail("encode", seq.status());
  v1::EncodeRequest request;
  request.set_model(*args->Get("model"));
  request.set_version(*version);
  request.set_character(args->GetOr("character", seq->character()));
  *request.mutable_sequence() = std::move(*seq);
  request.set_encode_iter(static_cast<int>(*iters));
  ModelClient model(ep.model, ep.timeout_s, ep.security);
  auto r = model.Encode(request);
  if (!r.ok()) return Fail("encode", r.status());
  if (r->codes_size() != static_cast<long long>(r->num_frames()) * r->rank()) {
    return Fail("encode", absl::DataLossError(absl::StrCat(
                              "server sent ", r->codes_size(), " codes for ",
                              r->num_frames(), " frames x rank ", r->rank())));
  }
  std::ostringstream csv;
  csv.precision(17);
  for (int k = 0; k < r->rank(); ++k) csv << (k ? "," : "") << "u" << k;
  csv << "\n";
  for (int f = 0; f < r->num_frames(); ++f) {
    for (int k = 0; k < r->rank(); ++k) {
      csv << (k ? "," : "") << r->codes(f * r->rank() + k);
    }
    csv << "\n";
  }
  if (auto st = WriteFileBytes(*args->Get("out"), csv.str()); !st.ok()) {
    return Fail("encode", st);
  }
  std::cout << "wrote " << *args->Get("out") << ": " << r->num_frames()
            << " frames x rank " << r->rank() << ", objective "
            << r->objective() << "\n";
  return 0;
}

}  // namespace toonstyle::cli
