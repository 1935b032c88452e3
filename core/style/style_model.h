// A trained style model: NNSF factors plus everything needed to use them on
// skeleton sequences (nnsf.md sections 1-5 end to end).
//
// Training takes labelled sequences (character = style, motion class =
// content), estimates each character's reference proportion, unifies every
// sequence to the template (Eq. 4), maps it into the positive box with the
// fixed FeatureMap, and runs TrainNnsf. Translation encodes a source clip with
// the source character's V fixed (Algorithm 1 lines 1-3), multiplies its codes
// with the target's V (X~ = U_src V_tgt), and maps the result back through
// the inverse feature map and W_tgt^-1, on the source's root trajectory
// (scaled by the target/source body size).
//
// Persistence (ToRepository/FromRepository) uses the model repository layout
// <root>/<model>/<version>/: meta.json + U.npy (all frames' codes stacked in
// character order), V_<c>.npy per character (c = index in `characters`,
// zero-padded to 3 digits), V_pooled.npy, W.npy, P.npy, labels.npy (class
// index of each frame of U, as float64), tempo.npy (#characters by 1),
// moment_mean.npy and moment_log_std.npy (#characters by 34),
// angle_mean.npy and angle_log_std.npy (#characters by 17).
//
// Training and translation follow options.mode / transfer / timing /
// smooth_seconds (nnsf_options.h, factor_training.h); the project's default
// is DefaultTranslationOptions(), the paper's reading stays selectable.
//
// Thread-safety: StyleModel is a plain value; a const StyleModel may be used
// by many threads at once (Translate/Encode only read it).
#pragma once

#include "core/style/factor_training.h"

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "core/factorization/nnsf.h"
#include "core/skeleton/feature_map.h"
#include "core/skeleton/sequence.h"
#include "core/skeleton/unify.h"
#include "core/store/model_repository.h"

namespace toonstyle::style {

struct StyleModel {
  nnsf::NnsfOptions options;                 // as trained (mode, rank, ...)
  std::vector<std::string> characters;       // sorted; index = factor index
  std::vector<std::string> motion_classes;   // sorted; index = class label
  std::vector<BodyProportion> proportions;   // per character, its own unit
  std::vector<std::string> units;            // per character, e.g. "cm"
  FeatureMap feature_map;
  nnsf::NnsfModel factors;
  std::vector<Eigen::VectorXi> labels;       // per character, class per frame
  StyleStatistics stats;                     // per character tempo, feature and joint-angle moments
  nlohmann::json training_summary;           // objective history, timings

  // Index of a character, or NotFound listing the known ones.
  absl::StatusOr<int> CharacterIndex(std::string_view name) const;
  int rank() const { return options.rank; }
};

// Training progress: stage ("unify", "pooled", "character <name>", "class
// term") and the latest record. Return false to cancel.
using TrainProgress = nnsf::ProgressCallback;

// Trains on labelled, complete sequences (every one needs a character, a
// motion class and no missing key points; the error names the sequence
// index). At least one character and one class.
absl::StatusOr<StyleModel> TrainStyleModel(
    const std::vector<SkeletonSequence>& sequences,
    const nnsf::NnsfOptions& options, const TrainProgress& progress = {});

// meta.json contents (without the repository's "files" section) and the
// factor matrices of a model.
nlohmann::json ModelMeta(const StyleModel& model);
std::map<std::string, Eigen::MatrixXd> ModelMatrices(const StyleModel& model);

// Rebuilds a model from a loaded repository version; DataLoss when the meta
// and the matrices disagree (names which field or matrix).
absl::StatusOr<StyleModel> ModelFromVersion(
    const store::ModelRepository::Version& version);

struct TranslateOptions {
  int encode_iter = 0;  // 0 = the model's options.encode_iter
};

struct TranslateResult {
  SkeletonSequence sequence;           // target proportions, source's space
  SkeletonSequence template_sequence;  // the same in template space
  double encode_objective = 0;         // final objective of the encoding
  int encode_iterations = 0;
  double time_scale = 1.0;             // output / source frames (timing)
};

// Character `source_character`'s clip `source` (its own proportions and
// space) performed in `target_character`'s style.
absl::StatusOr<TranslateResult> Translate(const StyleModel& model,
                                          const SkeletonSequence& source,
                                          std::string_view source_character,
                                          std::string_view target_character,
                                          const TranslateOptions& options = {});

struct EncodeResult {
  Eigen::MatrixXd codes;  // #frames by k, rows unit norm
  double objective = 0;
  int iterations = 0;
};

// Codes of a clip of a known character with its V fixed.
absl::StatusOr<EncodeResult> Encode(const StyleModel& model,
                                    const SkeletonSequence& sequence,
                                    std::string_view character,
                                    int encode_iter = 0);

// The project's default translation (mode aligned, transfer
// residual_moments, codes smoothed over 0.1 s, no timing) on top of the
// NnsfOptions defaults: the best of the evaluation table (README "Style
// translation"). NnsfOptions{} itself stays the paper's reading.
nnsf::NnsfOptions DefaultTranslationOptions();

// Options <-> JSON (meta.json "training_parameters").
nlohmann::json OptionsToJson(const nnsf::NnsfOptions& options);
absl::StatusOr<nnsf::NnsfOptions> OptionsFromJson(const nlohmann::json& j);

}  // namespace toonstyle::style
