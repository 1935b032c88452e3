// `toonstyle character put|list|show|delete`: drawn characters stored in the
// renderer, uploaded once and rendered by name (`render --stored`).
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "core/skeleton/joints.h"

namespace toonstyle::cli {
namespace {

constexpr char kCharacterUsage[] =
    "usage: toonstyle character put NAME DIR [--rest REST] [--replace]\n"
    "       toonstyle character list\n"
    "       toonstyle character show NAME [-o DIR]\n"
    "       toonstyle character delete NAME\n"
    "Characters stored by the renderer (its --data_dir/characters), rendered\n"
    "with `toonstyle render ... --stored NAME`.\n"
    "  put       uploads an AnimatedDrawings character folder: DIR/texture.png,\n"
    "            DIR/mask.png and DIR/char_cfg.yaml (the rest pose); the\n"
    "            renderer meshes it once and refuses a drawing it cannot pose\n"
    "  --rest R  the rest pose instead of char_cfg.yaml: a JSON file, or JSON\n"
    "            text, of 17 [x, y] pairs (or 34 numbers) in the drawing's\n"
    "            pixels, key points in the order of `toonstyle import` output\n"
    "  --replace replace a stored character of that name (else an error)\n"
    "  show      size, bytes, upload time and rest pose; -o DIR also writes\n"
    "            texture.png, mask.png and rest.json there\n";

// --rest: 17 [x, y] pairs or 34 numbers, from a file or inline JSON.
absl::Status ParseRest(const std::string& value, v1::Character* out) {
  std::string text = value;
  if (value.find('[') == std::string::npos) {
    auto bytes = ReadFileBytes(value);
    if (!bytes.ok()) return bytes.status();
    text = *std::move(bytes);
  }
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  auto bad = [&](const std::string& why) {
    return absl::InvalidArgumentError(absl::StrCat("--rest: ", why));
  };
  if (j.is_discarded() || !j.is_array()) return bad("not a JSON array");
  std::vector<double> values;
  for (const auto& e : j) {
    if (e.is_number()) {
      values.push_back(e.get<double>());
    } else if (e.is_array() && e.size() == 2 && e[0].is_number() && e[1].is_number()) {
      values.push_back(e[0].get<double>());
      values.push_back(e[1].get<double>());
    } else {
      return bad("entries must be numbers or [x, y] pairs");
    }
  }
  if (values.size() != 2 * kNumJoints) {
    return bad(absl::StrFormat("%d numbers given, 34 needed (17 key points)", values.size()));
  }
  for (double v : values) out->add_rest_points(v);
  return absl::OkStatus();
}

absl::Status LoadForPut(const std::string& name, const std::string& dir,
                        const std::optional<std::string>& rest, v1::Character* out) {
  out->set_name(name);
  const std::filesystem::path d(dir);
  for (const auto& [file, field] : {std::pair<const char*, std::string*>{"texture.png", out->mutable_texture_png()},
                                    {"mask.png", out->mutable_mask_png()}}) {
    auto bytes = ReadFileBytes((d / file).string());
    if (!bytes.ok()) return bytes.status();
    *field = *std::move(bytes);
  }
  if (rest) return ParseRest(*rest, out);
  auto cfg = ReadFileBytes((d / "char_cfg.yaml").string());
  if (!cfg.ok()) {
    return absl::NotFoundError(absl::StrCat(cfg.status().message(),
                                            " (give the rest pose with --rest instead)"));
  }
  out->set_char_cfg_yaml(*std::move(cfg));
  return absl::OkStatus();
}

void PrintInfo(const v1::CharacterInfo& c) {
  std::cout << c.name() << ": " << c.width() << " x " << c.height() << " px, " << c.bytes()
            << " bytes, stored " << c.created_at() << "\n";
}

int Show(RendererClient& renderer, const std::string& name, const std::optional<std::string>& out) {
  auto c = renderer.GetCharacter(name);
  if (!c.ok()) return Fail("character show", c.status());
  auto list = renderer.ListCharacters();
  if (!list.ok()) return Fail("character show", list.status());
  for (const auto& info : list->characters()) {
    if (info.name() == name) PrintInfo(info);
  }
  nlohmann::json rest = nlohmann::json::array();
  std::cout << "rest pose (x, y in the drawing's pixels):\n";
  for (int j = 0; j < kNumJoints && 2 * j + 1 < c->rest_points_size(); ++j) {
    const double x = c->rest_points(2 * j), y = c->rest_points(2 * j + 1);
    std::cout << absl::StrFormat("  %-16s %8.1f %8.1f\n", std::string(kJointNames[j]), x, y);
    rest.push_back({x, y});
  }
  if (out) {
    const std::filesystem::path d(*out);
    for (const auto& [file, bytes] : {std::pair<const char*, std::string>{"texture.png", c->texture_png()},
                                      {"mask.png", c->mask_png()},
                                      {"rest.json", rest.dump() + "\n"}}) {
      if (auto st = WriteFileBytes((d / file).string(), bytes); !st.ok()) {
        return Fail("character show", st);
      }
    }
    std::cout << "wrote " << (d / "texture.png").string() << ", mask.png, rest.json\n";
  }
  return 0;
}

}  // namespace

int RunCharacter(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  spec.value_flags = {"rest", "out"};
  spec.bool_flags = {"replace"};
  int code = 0;
  auto args = ParseOrExit("character", raw, spec, kCharacterUsage, &code);
  if (!args) return code;
  const auto& pos = args->positional();
  RendererClient renderer(ep.renderer, ep.timeout_s, ep.security);
  if (pos.size() == 3 && pos[0] == "put") {
    v1::Character c;
    if (auto st = LoadForPut(pos[1], pos[2], args->Get("rest"), &c); !st.ok()) {
      return Fail("character put", st);
    }
    auto info = renderer.PutCharacter(c, args->Has("replace"));
    if (!info.ok()) return Fail("character put", info.status());
    std::cout << "stored ";
    PrintInfo(*info);
    return 0;
  }
  if (pos.size() == 1 && pos[0] == "list") {
    auto list = renderer.ListCharacters();
    if (!list.ok()) return Fail("character list", list.status());
    if (list->characters_size() == 0) std::cout << "no characters\n";
    for (const auto& c : list->characters()) PrintInfo(c);
    return 0;
  }
  if (pos.size() == 2 && pos[0] == "show") return Show(renderer, pos[1], args->Get("out"));
  if (pos.size() == 2 && pos[0] == "delete") {
    if (auto st = renderer.DeleteCharacter(pos[1]); !st.ok()) return Fail("character delete", st);
    std::cout << "deleted " << pos[1] << "\n";
    return 0;
  }
  return UsageError("character", absl::InvalidArgumentError("bad arguments"), kCharacterUsage);
}

}  // namespace toonstyle::cli
