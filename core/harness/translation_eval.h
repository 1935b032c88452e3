// The style-translation evaluation of ../shared/docs/evaluation.md, end to
// end: a folder of BVH clips named <prefix>_<content>_<style>_<take>.bvh,
// the leave-one-(style, content)-out protocol, every method side by side and
// every metric in one table (issue 3).
//
// Data: each clip is projected with one orthographic camera (io::ImportBvh),
// unified to the template body (Eq. 4) with its style's proportion
// (estimated from all clips of that style: bone lengths are the performer's,
// not the motion's) and kept as #frames by 34 template points.
//
// Protocol, for every fold (s, m) = a style and a content with clips of both
// the target style s and a source style:
//   1. every method trains on all clips except those of (s, m);
//   2. sources: the clips of content m in style `source_style` (default
//      "normal" when present; otherwise every other style in turn);
//   3. each source is translated into style s and compared with every
//      held-out clip of (s, m).
//
// Metrics per (method, rank):
//   - rmse: reconstruction RMSE of the training frames (template units),
//     for methods that reconstruct them; the mean over folds;
//   - separability: 10-fold cross-validated accuracy of a 1-NN motion-class
//     classifier on the codes of every clip's frames (every `frame_stride`-th
//     frame), folds grouped by clip so that neighbouring frames of one clip
//     never sit on both sides; from a model trained on all clips; the same
//     on raw postures is reported as the "raw" reference;
//   - error: mean per-joint distance to the held-out clip after DTW, and
//     ratio = error / copy's error over the same translations;
//   - SRA / CRA: 1-NN classifiers on clip descriptors (eval::ClipDescriptor
//     with the root trajectory) in an LDA metric (eval::LdaProjection,
//     shrinkage 0.1), trained on every real clip except the held-out ones, label
//     each translation; content from the descriptor, style from the
//     descriptor minus the mean descriptor of its content (the translation
//     is scored as a performance of content m: "which style does this look
//     like?"). The source itself is a training clip, so copy scores SRA 0 and
//     CRA 1 by construction. hmean = harmonic mean of SRA and CRA;
//   - fd: Frechet distance between the z-scored descriptors of the
//     translations into style s and of the real clips of s (ridge 0.01),
//     averaged over target styles;
//   - train_s, translate_ms: wall time of one training and one translation.
// The "real" row scores the held-out clips themselves on the same
// classifiers: the ceiling any translation can reach.
//
// Thread-safety: RunTranslationEval runs folds on options.threads worker
// threads; the progress callback is called from them under a mutex.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/harness/rivals.h"
#include "core/io/bvh_import.h"

namespace toonstyle::harness {

struct EvalDataset {
  std::vector<std::string> styles;    // sorted
  std::vector<std::string> contents;  // sorted
  std::vector<LabeledClip> clips;
  std::vector<std::string> names;     // file stem per clip
  std::vector<std::string> warnings;  // skipped files, mapping fallbacks
};

struct LoadOptions {
  io::OrthoCamera camera;
  size_t max_clips = 10000;  // refuse folders with more clips than this
};

// Loads every *.bvh of `dir` (sorted by name). A file whose name does not
// parse as <prefix>_<content>_<style>_<take> is skipped with a warning; a
// file that fails to parse is an error naming it. Needs >= 2 styles.
absl::StatusOr<EvalDataset> LoadBvhFolder(const std::string& dir, const LoadOptions& options,
                                          const std::function<void(const std::string&)>& log = {});

// A method the runner can build once per fold and rank.
struct MethodSpec {
  std::string name;
  bool rank_dependent = false;  // trained once per rank in the sweep
  std::function<std::unique_ptr<TranslationMethod>(int rank)> make;
};

struct Fold {
  int style = 0;                  // target style s
  int content = 0;                // content m
  std::vector<int> held_out;      // clips of (s, m)
  std::vector<int> sources;       // clips translated into s
};

struct EvalOptions {
  std::string source_style = "normal";  // "" or absent from the data: every other style
  std::vector<int> ranks = {16};
  int threads = 2;
  int frame_stride = 5;      // separability: every n-th frame
  int separability_folds = 10;
  uint64_t seed = 1;         // fold shuffles of the separability CV
  // Keep at most this many folds (0 = all), chosen round-robin over target
  // styles in content order so every style keeps folds (--quick).
  int max_folds = 0;
  // The rank of the main table: every fold is run at it. Other ranks of the
  // sweep run on at most sweep_folds folds (0 = all), picked round-robin
  // over target styles like max_folds, so a 1..34 sweep fits the budget.
  int table_rank = 16;
  int sweep_folds = 0;
};

// One row of the table.
struct MethodResult {
  std::string method;
  int rank = 0;                 // 0 for rank-independent methods
  int folds = 0;                // folds this row was measured on
  double rmse = 0;              // NaN if not applicable
  double separability = 0;      // NaN if the method has no codes
  double error = 0;
  double ratio = 0;
  double sra = 0, cra = 0, hmean = 0;
  double fd = 0;
  double train_s = 0, translate_ms = 0;
  int translations = 0;
  int failures = 0;                    // translations that returned an error
  std::vector<double> sra_by_style;    // per target style (NaN: no fold)
  std::vector<double> cra_by_style;
  std::vector<std::string> notes;
};

struct EvalReport {
  std::vector<std::string> styles, contents;
  std::vector<Fold> folds;
  std::string source_style;          // as used ("" = each other style)
  double raw_separability = 0;       // 1-NN on raw postures
  std::vector<MethodResult> rows;    // methods x ranks, then "real"
  double seconds = 0;
};

// Indices of at most n folds (all if n <= 0), round-robin over target
// styles, each style starting at a different content; sorted.
std::vector<int> ThinFolds(const std::vector<Fold>& folds, int num_styles, int n);

// Every fold of the protocol (see header comment), in (style, content)
// order, then thinned to options.max_folds.
std::vector<Fold> MakeFolds(const EvalDataset& data, const EvalOptions& options,
                            std::string* source_style_used);

using EvalProgress = std::function<void(const std::string& line)>;

absl::StatusOr<EvalReport> RunTranslationEval(const EvalDataset& data,
                                              const std::vector<MethodSpec>& methods,
                                              const EvalOptions& options,
                                              const EvalProgress& progress = {});

}  // namespace toonstyle::harness
