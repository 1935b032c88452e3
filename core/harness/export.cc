// Clip and translation export (export.h).
#include "core/harness/export.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/store/file_util.h"
#include "core/store/npy.h"

namespace toonstyle::harness {
namespace {

namespace fs = std::filesystem;

absl::Status MakeDir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("creating '", dir.string(), "': ", ec.message()));
  return absl::OkStatus();
}

}  // namespace

absl::Status ExportClips(const std::string& dir, const EvalDataset& data) {
  if (absl::Status s = MakeDir(dir); !s.ok()) return s;
  std::string index = "name,style,content,fps\n";
  for (size_t i = 0; i < data.clips.size(); ++i) {
    const LabeledClip& c = data.clips[i];
    const fs::path base = fs::path(dir) / data.names[i];
    if (absl::Status s = store::WriteNpyFile(base.string() + ".npy", c.frames); !s.ok()) return s;
    if (absl::Status s = store::WriteNpyFile(base.string() + ".root.npy", c.root); !s.ok()) return s;
    absl::StrAppend(&index, data.names[i], ",", data.styles[c.style], ",", data.contents[c.content], ",",
                    c.fps, "\n");
  }
  return store::WriteFileSynced(fs::path(dir) / "index.csv", index);
}

absl::StatusOr<std::unique_ptr<TranslationExporter>> TranslationExporter::Create(const std::string& dir,
                                                                                const EvalDataset& data) {
  if (absl::Status s = MakeDir(dir); !s.ok()) return s;
  return std::unique_ptr<TranslationExporter>(new TranslationExporter(dir, data));
}

absl::Status TranslationExporter::Write(const TranslationRecord& r) {
  const std::string folder = r.rank > 0 ? absl::StrCat(r.method, "_k", r.rank) : r.method;
  // Method names may hold ':' '+' '=' (nnsf:aligned+moments): keep files portable.
  std::string safe = folder;
  std::replace_if(safe.begin(), safe.end(), [](char c) { return !(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'); }, '_');
  const std::string& target = data_.styles[r.fold->style];
  std::lock_guard<std::mutex> lock(mu_);
  if (absl::Status s = MakeDir(fs::path(dir_) / safe); !s.ok()) return s;
  std::string stem = absl::StrCat(data_.names[r.source], "__", target);
  // One source may be translated into one style by several folds only when
  // cells repeat; keep every file.
  fs::path file = fs::path(dir_) / safe / (stem + ".npy");
  for (int n = 2; fs::exists(file); ++n) file = fs::path(dir_) / safe / absl::StrCat(stem, "__", n, ".npy");
  if (absl::Status s = store::WriteNpyFile(file, r.clip->frames); !s.ok()) return s;
  fs::path root = file;
  root.replace_extension(".root.npy");
  if (absl::Status s = store::WriteNpyFile(root, r.clip->root); !s.ok()) return s;
  std::vector<std::string> held;
  for (int h : r.fold->held_out) held.push_back(data_.names[h]);
  const LabeledClip& src = data_.clips[r.source];
  rows_.push_back(absl::StrCat(r.method, ",", r.rank, ",", fs::relative(file, dir_).string(), ",",
                               data_.names[r.source], ",", data_.styles[src.style], ",", target, ",",
                               data_.contents[r.fold->content], ",", absl::StrJoin(held, "|"), ",",
                               src.fps, ",", r.gate ? 1 : 0));
  return absl::OkStatus();
}

absl::StatusOr<int> TranslationExporter::Finish() {
  std::lock_guard<std::mutex> lock(mu_);
  std::sort(rows_.begin(), rows_.end());
  std::string index =
      "method,rank,file,source,source_style,target_style,content,held_out,fps,gate\n" +
      absl::StrJoin(rows_, "\n") + (rows_.empty() ? "" : "\n");
  if (absl::Status s = store::WriteFileSynced(fs::path(dir_) / "index.csv", index); !s.ok()) return s;
  return static_cast<int>(rows_.size());
}

}  // namespace toonstyle::harness
