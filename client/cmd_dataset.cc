// `toonstyle import` and `toonstyle dataset ...`.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/commands.h"

namespace toonstyle::cli {
namespace {

constexpr char kImportUsage[] =
    "usage: toonstyle import FILE -o OUT.json [flags]\n"
    "Imports a motion file through the extractor and writes sequence JSON.\n"
    "  --format F          bvh|coco|openpose|json|csv|char_cfg (default: from\n"
    "                      the file name / content)\n"
    "  --character C       character label (BVH: else from the file name)\n"
    "  --class M           motion class label\n"
    "  --azimuth D         BVH camera azimuth, degrees\n"
    "  --elevation D       BVH camera elevation, degrees\n"
    "  --map kp=joint      BVH joint override, repeatable (e.g. r_wrist=RightHand)\n"
    "  --min-confidence X  COCO/OpenPose: weaker points count as missing\n"
    "  -o, --out PATH      output sequence (.json or .csv)\n";

constexpr char kDatasetUsage[] =
    "usage: toonstyle dataset <create|add|list|show|delete> ...\n"
    "  dataset create NAME\n"
    "  dataset add NAME FILE... [--create] [import flags]\n"
    "      .json/.csv sequence files are sent as they are; other files (BVH,\n"
    "      COCO, ...) are imported through the extractor first\n"
    "  dataset list\n"
    "  dataset show NAME\n"
    "  dataset delete NAME\n";

void PrintDataset(const v1::Dataset& d) {
  std::cout << d.name() << ": " << d.num_sequences() << " sequences, "
            << d.num_frames() << " frames; characters ["
            << absl::StrJoin(d.characters(), ", ") << "]; classes ["
            << absl::StrJoin(d.motion_classes(), ", ") << "]\n";
}

// A toonstyle sequence file (sent as it is) rather than a file for the
// extractor: .csv, or .json whose document carries the sequence format tag.
bool IsSequenceFile(const std::string& path) {
  auto ext = std::filesystem::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(c));
  if (ext == ".csv") return true;
  if (ext != ".json") return false;
  auto bytes = ReadFileBytes(path);
  if (!bytes.ok()) return false;
  const auto doc = nlohmann::json::parse(*bytes, nullptr, false);
  return doc.is_object() && doc.contains("format");
}

int DatasetAdd(const Endpoints& ep, const Args& args) {
  const auto& pos = args.positional();
  if (pos.size() < 3) {
    return UsageError("dataset add", absl::InvalidArgumentError(
                                         "needs a dataset name and files"),
                      kDatasetUsage);
  }
  auto flags = ImportFlagsFromArgs(args);
  if (!flags.ok()) return UsageError("dataset add", flags.status(), kDatasetUsage);
  ExtractorClient extractor(ep.extractor, ep.timeout_s, ep.security);
  v1::AddSequencesRequest request;
  request.set_dataset(pos[1]);
  request.set_create_if_missing(args.Has("create"));
  for (size_t i = 2; i < pos.size(); ++i) {
    const std::string& path = pos[i];
    v1::SkeletonSequence seq;
    if (IsSequenceFile(path) && flags->format == v1::MOTION_FORMAT_UNSPECIFIED) {
      auto loaded = LoadSequenceProto(path);
      if (!loaded.ok()) return Fail("dataset add", loaded.status());
      seq = std::move(*loaded);
      if (!flags->character.empty()) seq.set_character(flags->character);
      if (!flags->motion_class.empty()) seq.set_motion_class(flags->motion_class);
    } else {
      auto imported = ImportFile(extractor, path, *flags);
      if (!imported.ok()) return Fail("dataset add", imported.status());
      for (const auto& w : imported->warnings()) {
        std::cerr << path << ": warning: " << w << "\n";
      }
      seq = imported->sequence();
    }
    if (seq.character().empty() || seq.motion_class().empty()) {
      return Fail("dataset add",
                  absl::InvalidArgumentError(absl::StrCat(
                      path, ": needs a character and a motion class label "
                            "(use --character / --class)")));
    }
    *request.add_sequences() = std::move(seq);
  }
  ModelClient model(ep.model, ep.timeout_s, ep.security);
  auto response = model.AddSequences(request);
  if (!response.ok()) return Fail("dataset add", response.status());
  std::cout << "added " << response->ids_size() << " sequences\n";
  PrintDataset(response->dataset());
  return 0;
}

}  // namespace

int RunImport(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  AddImportFlags(&spec);
  spec.value_flags.insert("out");
  int code = 0;
  auto args = ParseOrExit("import", raw, spec, kImportUsage, &code);
  if (!args) return code;
  if (args->positional().size() != 1 || !args->Get("out")) {
    return UsageError("import", absl::InvalidArgumentError(
                                    "needs one input FILE and -o OUT"),
                      kImportUsage);
  }
  auto flags = ImportFlagsFromArgs(*args);
  if (!flags.ok()) return UsageError("import", flags.status(), kImportUsage);
  ExtractorClient extractor(ep.extractor, ep.timeout_s, ep.security);
  auto response = ImportFile(extractor, args->positional()[0], *flags);
  if (!response.ok()) return Fail("import", response.status());
  const std::string out = *args->Get("out");
  if (auto st = SaveSequenceProto(out, response->sequence()); !st.ok()) {
    return Fail("import", st);
  }
  for (const auto& w : response->warnings()) std::cerr << "warning: " << w << "\n";
  const auto& s = response->sequence();
  std::cout << "wrote " << out << ": " << s.num_frames() << " frames at "
            << s.fps() << " fps, character '" << s.character() << "', class '"
            << s.motion_class() << "', " << response->warnings_size()
            << " warnings\n";
  return 0;
}

int RunDataset(const Endpoints& ep, const ArgList& raw) {
  ArgSpec spec;
  AddImportFlags(&spec);
  spec.bool_flags.insert("create");
  int code = 0;
  auto args = ParseOrExit("dataset", raw, spec, kDatasetUsage, &code);
  if (!args) return code;
  const auto& pos = args->positional();
  if (pos.empty()) {
    return UsageError("dataset", absl::InvalidArgumentError("needs a subcommand"),
                      kDatasetUsage);
  }
  const std::string& sub = pos[0];
  if (sub == "add") return DatasetAdd(ep, *args);
  ModelClient model(ep.model, ep.timeout_s, ep.security);
  if (sub == "list") {
    auto r = model.ListDatasets();
    if (!r.ok()) return Fail("dataset list", r.status());
    if (r->datasets_size() == 0) std::cout << "no datasets\n";
    for (const auto& d : r->datasets()) PrintDataset(d);
    return 0;
  }
  if (pos.size() != 2) {
    return UsageError("dataset " + sub,
                      absl::InvalidArgumentError("needs exactly one NAME"),
                      kDatasetUsage);
  }
  const std::string& name = pos[1];
  if (sub == "create") {
    auto d = model.CreateDataset(name);
    if (!d.ok()) return Fail("dataset create", d.status());
    std::cout << "created ";
    PrintDataset(*d);
    return 0;
  }
  if (sub == "show") {
    auto r = model.GetDataset(name);
    if (!r.ok()) return Fail("dataset show", r.status());
    PrintDataset(r->dataset());
    for (const auto& s : r->sequences()) {
      std::cout << "  #" << s.id() << "  " << s.character() << " / "
                << s.motion_class() << "  " << s.num_frames() << " frames @ "
                << s.fps() << " fps\n";
    }
    return 0;
  }
  if (sub == "delete") {
    if (auto st = model.DeleteDataset(name); !st.ok()) {
      return Fail("dataset delete", st);
    }
    std::cout << "deleted " << name << "\n";
    return 0;
  }
  return UsageError("dataset", absl::InvalidArgumentError(absl::StrCat(
                                   "unknown subcommand '", sub, "'")),
                    kDatasetUsage);
}

}  // namespace toonstyle::cli
