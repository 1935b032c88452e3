// The style-translation evaluation of ../shared/docs/evaluation.md, end to
// end: labelled clips (dataset.h), the leave-one-(style, content)-out
// protocol, every method side by side, every judge (judges.h) in one table.
//
// Protocol, for every fold (s, m) = a style and a content with clips of both
// the target style s and a source style (MakeFolds):
//   1. the fold's view of the data (FoldClips): style s's proportion
//      re-estimated without the held-out cell;
//   2. the judges of the fold (FoldJudges) from its real clips except the
//      held-out ones;
//   3. every method trains on all clips except those of (s, m);
//   4. every source (a clip of content m in the source style, default
//      "normal"; without one, every other style in turn) is translated into
//      s and judged against the held-out clips.
// The `real` row judges the held-out clips themselves: the classifiers'
// ceiling, and (where a cell has two takes) the level one real take reaches
// against the other on the ground truth and in retrieval.
//
// Per (method, rank), means over translations:
//   rmse, sep: reconstruction RMSE of the training frames; grouped 10-fold
//     1-NN motion-class accuracy of the codes of a model on all clips (raw
//     postures are the reference);
//   error, ratio: DTW per-joint error to the held-out clips, and / copy's;
//   angle_error, angle_ratio: bone-angle error (degrees), and / copy's;
//   gate: share of translations that pass the plausibility gate; stretch,
//     skating, drift: its measures (eval/plausibility.h);
//   sra, cra: classifier 1 (eval::ClipDescriptor); sra2, cra2: classifier 2
//     (eval::DynamicsDescriptor); top1, mean_rank: retrieval of the target
//     style by bone-angle DTW among the real clips of content m;
//   score: the harmonic mean of the style score mean(sra2, top1) and the
//     content score cra2, the combined score of evaluation.md; hmean: the
//     old one, of sra and cra.
// Gated: a translation that fails the gate counts as unrecognized in sra,
// cra, sra2, cra2 and top1 (and ranks last), so none of them rewards a clip
// that is not a body on the ground.
//
// Thread-safety: RunTranslationEval runs folds on options.threads worker
// threads; the progress callback and the sink are called from them, one call
// at a time.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/harness/dataset.h"
#include "core/harness/judges.h"
#include "core/harness/rivals.h"

namespace toonstyle::harness {

// A method the runner can build once per fold and rank.
struct MethodSpec {
  std::string name;
  bool rank_dependent = false;  // trained once per rank in the sweep
  std::function<std::unique_ptr<TranslationMethod>(int rank)> make;
};

// One translation as the runner judged it (for --export_translations).
struct TranslationRecord {
  std::string method;
  int rank = 0;              // 0 for rank-independent methods
  const Fold* fold = nullptr;
  int source = 0;            // clip index
  const TranslatedClip* clip = nullptr;  // root filled in (the source's if the method gave none)
  bool gate = true;
};
using TranslationSink = std::function<absl::Status(const TranslationRecord&)>;

struct EvalOptions {
  std::string source_style = "normal";  // "" or absent from the data: every other style
  std::vector<int> ranks = {16};
  int threads = 2;
  int frame_stride = 5;      // separability: every n-th frame
  int separability_folds = 10;
  uint64_t seed = 1;         // fold shuffles of the separability CV
  // Keep at most this many folds (0 = all), round-robin over target styles
  // in content order so every style keeps folds (--quick).
  int max_folds = 0;
  // The rank of the main table: every fold is run at it. Other ranks of the
  // sweep run on at most sweep_folds folds (0 = all), picked round-robin
  // over target styles like max_folds, so a 1..34 sweep fits the budget.
  int table_rank = 16;
  int sweep_folds = 0;
  JudgeOptions judges;
  TranslationSink sink;  // optional; an error from it ends the run
};

// One row of the table (see the header comment for every field).
struct MethodResult {
  std::string method;
  int rank = 0;                 // 0 for rank-independent methods
  int folds = 0;                // folds this row was measured on
  double rmse = kNotMeasured;
  double separability = kNotMeasured;
  double error = kNotMeasured, ratio = kNotMeasured;
  double angle_error = kNotMeasured, angle_ratio = kNotMeasured;
  int ground_truth = 0;         // translations with a ground truth (real: cells with 2+ takes)
  double gate = kNotMeasured;
  double stretch = kNotMeasured, skating = kNotMeasured, drift = kNotMeasured;
  double sra = 0, cra = 0, hmean = 0;
  double sra2 = 0, cra2 = 0;
  double top1 = kNotMeasured, mean_rank = kNotMeasured;
  int retrieved = 0;            // translations ranked (real: cells with 2+ takes)
  double style_score = 0, content_score = 0, score = 0;
  double fd = kNotMeasured;
  double train_s = kNotMeasured, translate_ms = kNotMeasured;
  int translations = 0;
  int failures = 0;                    // translations that returned an error
  // Per target style (NaN: no fold).
  std::vector<double> sra_by_style, cra_by_style, sra2_by_style, cra2_by_style, top1_by_style;
  std::vector<std::string> notes;      // distinct remarks and failure messages
  std::vector<std::string> gate_failures;  // a few reasons, for the log
};

struct EvalReport {
  std::vector<std::string> styles, contents;
  std::vector<Fold> folds;
  std::string source_style;          // as used ("" = each other style)
  double raw_separability = 0;       // 1-NN on raw postures
  std::vector<MethodResult> rows;    // methods x ranks, then "real"
  std::string settings;              // what ran (iterations etc.), for the table
  double seconds = 0;
};

using EvalProgress = std::function<void(const std::string& line)>;

absl::StatusOr<EvalReport> RunTranslationEval(const EvalDataset& data,
                                              const std::vector<MethodSpec>& methods,
                                              const EvalOptions& options,
                                              const EvalProgress& progress = {});

}  // namespace toonstyle::harness
