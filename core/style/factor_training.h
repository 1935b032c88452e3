// Training and translation on feature matrices, shared by the model service
// (StyleModel, style_model.h) and the evaluation (eval_methods.h): the NNSF
// modes of nnsf_options.h plus the parts that need whole clips rather than
// frames (nnsf.md section 5, beyond the paper):
//   - mode "aligned": the rows of NnsfData::aligned come from dynamic time
//     warping (core/motion/dtw.h) of every clip of a motion class to a pivot
//     clip of the same class (the pivot character is the one with the most
//     clips, so it is the best connected; ties go to the lower index);
//   - the tempo model for `timing`: log clip duration = tau_character +
//     mu_class, least squares over the observed (character, class) cells,
//     sum(tau) = 0; a translation from a to b is resampled in time by
//     exp(tau_b - tau_a);
//   - `transfer`: "codes" (X~ = U_src V_tgt), "residual"
//     (X~ = X_src + U_src (V_tgt - V_src)), "moments" (each feature's mean
//     and spread over the clip moved by the characters' offsets in a two-way
//     additive model of per-clip mean and log standard deviation, fitted
//     like the tempo: X~ = mu + (a_tgt - a_src) + (X - mu) .* exp(b_tgt -
//     b_src), mu the source clip's mean), "residual_moments" (moments plus
//     the mean-free residual delta of the codes) or "angles" (the same model
//     on joint angles, style_statistics.h TransferAngles: every bone keeps
//     its length).
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/factorization/nnsf.h"
#include "core/factorization/nnsf_options.h"
#include "core/skeleton/feature_map.h"
#include "core/style/style_statistics.h"

namespace toonstyle::style {

struct TrainedFactors {
  nnsf::NnsfModel factors;
  nnsf::TrainSummary summary;
  std::vector<Eigen::VectorXi> labels;  // per character, class per frame
  StyleStatistics stats;  // tempo, feature and joint-angle moments
  int aligned_rows = 0;  // rows of the joint problem ("aligned" mode)
  // sqrt(mean (X - U V)^2) over every training frame and feature (feature
  // units), and the number of frames.
  double reconstruction_rmse = 0;
  int64_t frames = 0;
};

// Every clip needs >= 1 frame, labels in range, finite non-negative X of one
// width; every character at least one clip. Errors name the clip.
// `map` turns features back into template postures (for the joint-angle
// statistics).
absl::StatusOr<TrainedFactors> TrainFactors(const std::vector<FeatureClip>& clips,
                                            int num_characters, int num_classes,
                                            const nnsf::NnsfOptions& options,
                                            const FeatureMap& map = {},
                                            const nnsf::ProgressCallback& cb = {});

// NnsfData::aligned for mode "aligned", every `stride`-th pivot frame.
// Frame indices refer to each character's clips stacked in input order.
absl::StatusOr<Eigen::MatrixXi> BuildAlignedRows(const std::vector<FeatureClip>& clips,
                                                 int num_characters, int num_classes,
                                                 int stride = 2);

struct TranslatedFeatures {
  Eigen::MatrixXd X;          // translated features (#frames may differ with timing)
  Eigen::MatrixXd codes;      // the source's codes, #source frames by k
                              // (empty for transfers "moments" and "angles",
                              // which need none)
  double time_scale = 1.0;    // output frames / source frames (1 without timing)
  double encode_objective = 0;  // 0 / 0 when no encoding ran
  int encode_iterations = 0;
};

// Source features of character `src` rendered with character `tgt`'s style,
// by options.transfer, options.timing and options.smooth_seconds (fps: the
// clip's frame rate, > 0). encode_iter <= 0 uses the options' value.
absl::StatusOr<TranslatedFeatures> TranslateFeatures(const nnsf::NnsfModel& model,
                                                     const StyleStatistics& stats,
                                                     const FeatureMap& map,
                                                     const nnsf::NnsfOptions& options,
                                                     const Eigen::MatrixXd& X_src, int src,
                                                     int tgt, double fps, int encode_iter = 0);

}  // namespace toonstyle::style
