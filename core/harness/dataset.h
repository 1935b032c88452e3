// The data of the style-translation evaluation (evaluation.md): labelled
// clips, each kept both as imported (world space, its own unit) and in
// template space, and the per-fold view in which nothing depends on the
// held-out cell.
//
// A style plays the part of a character, a content that of a motion class.
// Template space: each clip is unified (Eq. 4, core/skeleton/unify.h) with
// its style's proportion, estimated from that style's clips (bone lengths
// are the performer's, not the motion's). Within a fold (s, m) the proportion
// of style s is estimated again without the held-out clips of (s, m), and
// every clip of s is unified with it (FoldClips), so no method or judge sees
// the held-out cell through the proportion.
//
// Thread-safety: plain values; FoldClips is a pure function.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/harness/rivals.h"
#include "core/io/bvh_import.h"
#include "core/skeleton/sequence.h"
#include "core/skeleton/unify.h"

namespace toonstyle::harness {

struct EvalDataset {
  std::vector<std::string> styles;    // sorted
  std::vector<std::string> contents;  // sorted
  // Per clip, in file-name order: the name, the imported sequence (world
  // space, y up; character = style, motion_class = content) and its
  // template-space clip with labels (unified with `proportions`).
  std::vector<std::string> names;
  std::vector<SkeletonSequence> sequences;
  std::vector<LabeledClip> clips;
  std::vector<BodyProportion> proportions;  // per style, from all its clips
  std::vector<std::string> warnings;        // skipped files and styles, fallbacks
};

// A clip's place in the protocol: a fold (s, m) holds out every clip of
// (s, m) and translates `sources` (clips of content m in other styles) into s.
struct Fold {
  int style = 0;                  // target style s
  int content = 0;                // content m
  std::vector<int> held_out;      // clips of (s, m)
  std::vector<int> sources;       // clips translated into s
};

struct LoadOptions {
  io::OrthoCamera camera;
  size_t max_clips = 10000;  // refuse folders with more clips than this
  // Fail on the first file that cannot be read or imported, or style whose
  // proportion cannot be estimated; otherwise such files and styles are
  // reported in EvalDataset::warnings and skipped.
  bool strict = false;
};

// Loads every *.bvh of `dir` (sorted by name; file names
// <prefix>_<content>_<style>_<take>, see io::ParseLabeledClipName) and builds
// the dataset with MakeDataset. Files whose names do not parse are skipped
// with a warning in any mode. Errors: the folder is missing or unreadable,
// holds more than max_clips files, a bad file in strict mode, fewer than two
// usable styles.
absl::StatusOr<EvalDataset> LoadBvhFolder(const std::string& dir, const LoadOptions& options,
                                          const std::function<void(const std::string&)>& log = {});

// The dataset of labelled sequences (world or image space, complete: no
// missing key points; character = style, motion_class = content; names one
// per sequence). A sequence that cannot be unified, or a style whose
// proportion cannot be estimated, is skipped with a warning (an error when
// strict). Needs >= 2 styles left.
absl::StatusOr<EvalDataset> MakeDataset(std::vector<SkeletonSequence> sequences,
                                        std::vector<std::string> names, bool strict = false,
                                        std::vector<std::string> warnings = {});

// Template-space clip of one sequence with a proportion (root in template
// units relative to frame 0, i.e. divided by the proportion's standing
// height). Errors name the sequence.
absl::StatusOr<LabeledClip> UnifyClip(const SkeletonSequence& seq, const BodyProportion& proportion,
                                      int style, int content, const std::string& name);

struct FoldOptions {
  // Source style: "normal" when present; "" or a style absent from the data:
  // every other style in turn.
  std::string source_style = "normal";
  // Keep at most this many folds (0 = all), round-robin over target styles
  // (ThinFolds), so every style keeps folds.
  int max_folds = 0;
};

// Every fold (see Fold) in (style, content) order: one per cell (s, m) with s
// not the source style and a source clip of content m; then thinned to
// max_folds. *source_style_used (may be null) receives the source style
// actually used ("" = each other style).
std::vector<Fold> MakeFolds(const EvalDataset& data, const FoldOptions& options,
                            std::string* source_style_used);

// Indices of at most n folds (all if n <= 0), round-robin over target
// styles, each style starting at a different content; sorted.
std::vector<int> ThinFolds(const std::vector<Fold>& folds, int num_styles, int n);

// All clips as fold `fold` sees them: data.clips, except that the clips of
// the target style are unified with its proportion estimated from its clips
// outside the held-out cell (*proportion receives it; may be null).
absl::StatusOr<std::vector<LabeledClip>> FoldClips(const EvalDataset& data, const Fold& fold,
                                                   BodyProportion* proportion = nullptr);

}  // namespace toonstyle::harness
