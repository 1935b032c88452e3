// Loading, unification and folds of the evaluation data (dataset.h).
#include "core/harness/dataset.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/io/bvh.h"
#include "core/skeleton/bones.h"

namespace toonstyle::harness {
namespace {

int IndexOf(const std::vector<std::string>& sorted, const std::string& name) {
  return static_cast<int>(std::lower_bound(sorted.begin(), sorted.end(), name) - sorted.begin());
}

absl::StatusOr<BodyProportion> StyleProportion(const std::vector<SkeletonSequence>& seqs,
                                               const std::string& style,
                                               const std::vector<bool>* skip = nullptr) {
  std::vector<const SkeletonSequence*> mine;
  for (size_t i = 0; i < seqs.size(); ++i) {
    if (seqs[i].character == style && (skip == nullptr || !(*skip)[i])) mine.push_back(&seqs[i]);
  }
  if (mine.empty()) return absl::FailedPreconditionError(absl::StrCat("style '", style, "' has no clips"));
  return EstimateProportion(ConcatenateFrames(mine));
}

}  // namespace

absl::StatusOr<LabeledClip> UnifyClip(const SkeletonSequence& seq, const BodyProportion& proportion,
                                      int style, int content, const std::string& name) {
  absl::StatusOr<Unifier> u = Unifier::Create(proportion);
  if (!u.ok()) return absl::InvalidArgumentError(absl::StrCat(name, ": ", u.status().message()));
  absl::StatusOr<UnifiedSequence> t = u->ToTemplate(seq);
  if (!t.ok()) return absl::InvalidArgumentError(absl::StrCat(name, ": ", t.status().message()));
  LabeledClip c;
  c.frames = t->templ.points;
  if (!c.frames.allFinite())
    return absl::InvalidArgumentError(absl::StrCat(name, ": missing or non-finite key points after unification"));
  const double height = StandingHeight(proportion);
  c.root = Eigen::MatrixXd::Zero(c.frames.rows(), 2);
  if (t->root.allFinite() && t->root.rows() > 0 && height > 0) {
    // Root travel in template units: the template's unit is the standing height.
    Eigen::MatrixXd r = (t->root.rowwise() - t->root.row(0)) / height;
    if (seq.space == CoordinateSpace::kImage) r.col(1) *= -1;  // y up, as the postures
    c.root = r;
  }
  c.style = style;
  c.content = content;
  c.fps = seq.fps > 0 ? seq.fps : 30.0;
  return c;
}

absl::StatusOr<EvalDataset> MakeDataset(std::vector<SkeletonSequence> sequences,
                                        std::vector<std::string> names, bool strict,
                                        std::vector<std::string> warnings) {
  if (names.size() != sequences.size())
    return absl::InvalidArgumentError(
        absl::StrCat(names.size(), " names for ", sequences.size(), " sequences"));
  EvalDataset data;
  data.warnings = std::move(warnings);
  auto skip = [&](const std::string& what) -> absl::Status {
    if (strict) return absl::InvalidArgumentError(what);
    data.warnings.push_back(absl::StrCat("skipped ", what));
    return absl::OkStatus();
  };
  // Styles whose proportion cannot be estimated are dropped first.
  std::set<std::string> style_names;
  for (const auto& s : sequences) style_names.insert(s.character);
  std::map<std::string, BodyProportion> prop;
  for (const std::string& style : style_names) {
    absl::StatusOr<BodyProportion> p = StyleProportion(sequences, style);
    if (!p.ok()) {
      if (absl::Status st = skip(absl::StrCat("style '", style, "': ", p.status().message())); !st.ok())
        return st;
      continue;
    }
    prop[style] = *p;
  }
  // Then sequences that do not unify (a missing key point, ...).
  std::vector<int> keep;
  std::vector<LabeledClip> unified(sequences.size());
  for (size_t i = 0; i < sequences.size(); ++i) {
    auto it = prop.find(sequences[i].character);
    if (it == prop.end()) continue;
    absl::StatusOr<LabeledClip> c = UnifyClip(sequences[i], it->second, 0, 0, names[i]);
    if (!c.ok()) {
      if (absl::Status st = skip(std::string(c.status().message())); !st.ok()) return st;
      continue;
    }
    unified[i] = *std::move(c);
    keep.push_back(static_cast<int>(i));
  }
  std::set<std::string> styles, contents;
  for (int i : keep) {
    styles.insert(sequences[i].character);
    contents.insert(sequences[i].motion_class);
  }
  data.styles.assign(styles.begin(), styles.end());
  data.contents.assign(contents.begin(), contents.end());
  if (data.styles.size() < 2)
    return absl::InvalidArgumentError(absl::StrCat(
        data.styles.size(), " usable style(s) among the labelled clips; need >= 2",
        data.warnings.empty() ? "" : absl::StrCat(" (", data.warnings.back(), ")")));
  for (const std::string& s : data.styles) data.proportions.push_back(prop[s]);
  for (int i : keep) {
    LabeledClip c = std::move(unified[i]);
    c.style = IndexOf(data.styles, sequences[i].character);
    c.content = IndexOf(data.contents, sequences[i].motion_class);
    data.clips.push_back(std::move(c));
    data.names.push_back(std::move(names[i]));
    data.sequences.push_back(std::move(sequences[i]));
  }
  return data;
}

absl::StatusOr<EvalDataset> LoadBvhFolder(const std::string& dir, const LoadOptions& options,
                                          const std::function<void(const std::string&)>& log) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    return absl::NotFoundError(absl::StrCat("BVH folder '", dir, "' does not exist or is not a directory"));
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") files.push_back(e.path());
  }
  if (ec) return absl::UnavailableError(absl::StrCat("listing '", dir, "': ", ec.message()));
  std::sort(files.begin(), files.end());
  if (files.size() > options.max_clips)
    return absl::ResourceExhaustedError(absl::StrCat("'", dir, "' holds ", files.size(),
                                                     " BVH files, more than the limit of ",
                                                     options.max_clips));
  std::vector<SkeletonSequence> seqs;
  std::vector<std::string> names, warnings;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string file = files[i].filename().string();
    absl::StatusOr<io::ClipLabels> l = io::ParseLabeledClipName(files[i].stem().string());
    if (!l.ok()) {
      warnings.push_back(absl::StrCat("skipped ", file, ": ", l.status().message()));
      continue;
    }
    absl::StatusOr<io::BvhClip> clip = io::ReadBvhFile(files[i].string());
    absl::StatusOr<io::BvhImport> imp = absl::UnknownError("");
    if (clip.ok()) {
      io::BvhImportOptions io_options;
      io_options.camera = options.camera;
      io_options.character = l->style;
      io_options.motion_class = l->content;
      imp = io::ImportBvh(*clip, io_options);
    }
    const absl::Status st = !clip.ok() ? clip.status() : imp.status();
    if (st.ok() && imp->sequence.num_frames() < 2) {
      warnings.push_back(absl::StrCat("skipped ", file, ": fewer than 2 frames"));
      continue;
    }
    if (!st.ok()) {
      const std::string what = absl::StrCat(file, ": ", st.message());
      if (options.strict) return absl::Status(st.code(), what);
      warnings.push_back(absl::StrCat("skipped ", what));
      continue;
    }
    seqs.push_back(std::move(imp->sequence));
    names.push_back(files[i].stem().string());
    if (log && (seqs.size() % 25 == 0 || i + 1 == files.size()))
      log(absl::StrFormat("loaded %d/%d clips", i + 1, files.size()));
  }
  return MakeDataset(std::move(seqs), std::move(names), options.strict, std::move(warnings));
}

absl::StatusOr<std::vector<LabeledClip>> FoldClips(const EvalDataset& data, const Fold& fold,
                                                   BodyProportion* proportion) {
  std::vector<bool> held(data.sequences.size(), false);
  for (int h : fold.held_out) held[h] = true;
  absl::StatusOr<BodyProportion> p = StyleProportion(data.sequences, data.styles[fold.style], &held);
  if (!p.ok())
    return absl::FailedPreconditionError(absl::StrCat(
        "style '", data.styles[fold.style], "' without its '", data.contents[fold.content],
        "' clips: ", p.status().message()));
  std::vector<LabeledClip> out = data.clips;
  for (size_t i = 0; i < out.size(); ++i) {
    if (out[i].style != fold.style) continue;
    absl::StatusOr<LabeledClip> c = UnifyClip(data.sequences[i], *p, fold.style, out[i].content, data.names[i]);
    if (!c.ok()) return c.status();
    out[i] = *std::move(c);
  }
  if (proportion != nullptr) *proportion = *p;
  return out;
}

std::vector<Fold> MakeFolds(const EvalDataset& data, const FoldOptions& options,
                            std::string* source_style_used) {
  const int S = static_cast<int>(data.styles.size());
  const int M = static_cast<int>(data.contents.size());
  int src = -1;
  for (int s = 0; s < S; ++s) {
    if (!options.source_style.empty() && data.styles[s] == options.source_style) src = s;
  }
  if (source_style_used != nullptr) *source_style_used = src >= 0 ? data.styles[src] : "";
  std::vector<std::vector<std::vector<int>>> cell(S, std::vector<std::vector<int>>(M));
  for (size_t i = 0; i < data.clips.size(); ++i)
    cell[data.clips[i].style][data.clips[i].content].push_back(static_cast<int>(i));
  std::vector<Fold> all;
  for (int s = 0; s < S; ++s) {
    if (s == src) continue;
    for (int m = 0; m < M; ++m) {
      if (cell[s][m].empty()) continue;
      Fold f;
      f.style = s;
      f.content = m;
      f.held_out = cell[s][m];
      for (int o = 0; o < S; ++o) {
        if (o == s || (src >= 0 && o != src)) continue;
        f.sources.insert(f.sources.end(), cell[o][m].begin(), cell[o][m].end());
      }
      if (!f.sources.empty()) all.push_back(std::move(f));
    }
  }
  std::vector<Fold> out;
  for (int idx : ThinFolds(all, S, options.max_folds)) out.push_back(all[idx]);
  return out;
}

std::vector<int> ThinFolds(const std::vector<Fold>& folds, int num_styles, int n) {
  std::vector<int> out;
  if (n <= 0 || static_cast<int>(folds.size()) <= n) {
    for (size_t i = 0; i < folds.size(); ++i) out.push_back(static_cast<int>(i));
    return out;
  }
  std::vector<std::vector<int>> by_style(num_styles);
  for (size_t i = 0; i < folds.size(); ++i) by_style[folds[i].style].push_back(static_cast<int>(i));
  for (int round = 0; static_cast<int>(out.size()) < n; ++round) {
    bool any = false;
    for (int s = 0; s < num_styles && static_cast<int>(out.size()) < n; ++s) {
      const auto& v = by_style[s];
      if (round >= static_cast<int>(v.size())) continue;
      out.push_back(v[(round + s) % v.size()]);
      any = true;
    }
    if (!any) break;
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace toonstyle::harness
