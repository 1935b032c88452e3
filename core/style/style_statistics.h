// Per-character statistics of how characters move, fitted over the
// (character, class) cells of a training set, and the transfers that move a
// clip's statistics from one character to another (beyond the paper; the
// `moments`, `angles` and `timing` options of nnsf_options.h):
//   - feature moments: each feature's per-clip mean and log spread;
//   - joint-angle moments: each joint angle's (core/skeleton/bones.h
//     JointAngles) per-clip mean and log spread, so that a transfer moves
//     how a character holds and swings its joints while every bone keeps its
//     length (a skeleton by construction);
//   - tempo: log clip duration.
// Each statistic is fitted with the same two-way additive model, value(clip)
// ~ a[character] + b[class] over the observed cells, so a character's offset
// is not confounded with the classes it happened to perform.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/skeleton/feature_map.h"

namespace toonstyle::style {

// One clip as NNSF features (#frames by d, >= 0) with its labels.
struct FeatureClip {
  Eigen::MatrixXd X;
  int character = 0;
  int motion_class = 0;
};

// Per character offsets of the per-clip feature statistics (#characters by
// d each; centred over characters): mean and log(std + kMomentStdFloor).
struct StyleMoments {
  Eigen::MatrixXd mean;
  Eigen::MatrixXd log_std;
};
// Added to a clip's standard deviation before the log (feature units), so
// still coordinates do not produce huge ratios.
inline constexpr double kMomentStdFloor = 1e-3;
// Spread ratios are capped at exp(+-kMaxLogScale).
inline constexpr double kMaxLogScale = 1.5;
// Added to a joint angle's per-clip standard deviation (radians) before the
// log, so a joint that barely moves does not produce huge ratios.
inline constexpr double kAngleStdFloor = 0.02;

// Everything a translation needs beyond the factors.
struct StyleStatistics {
  // Per character log-tempo tau (sum 0); zeros when no class is shared.
  Eigen::VectorXd tempo;
  // Feature moments (#characters by d).
  StyleMoments moments;
  // Joint-angle moments (#characters by 17, radians; column 0 unused).
  StyleMoments angles;
  // NNSF code moments (#characters by k), for transfer "code_moments".
  StyleMoments codes;
};

// Two-way additive model value(clip) ~ tau[character] + mu[class] over the
// observed (character, class) cells (clip values averaged per cell), least
// squares by alternating means, tau centred over characters. values:
// #clips by dim, row i for clips[i]. Returns tau, #characters by dim.
Eigen::MatrixXd FitAdditive(const std::vector<FeatureClip>& clips, const Eigen::MatrixXd& values,
                            int num_characters, int num_classes);

// The style moments (see StyleMoments) of the clips.
StyleMoments FitMoments(const std::vector<FeatureClip>& clips, int num_characters,
                        int num_classes);

// The moment transfer of one clip X from character src to tgt.
Eigen::MatrixXd TransferMoments(const Eigen::MatrixXd& X, const StyleMoments& m, int src, int tgt);

// The fitted tempo offsets (see header comment).
Eigen::VectorXd FitTempo(const std::vector<FeatureClip>& clips, int num_characters,
                         int num_classes);

// The joint-angle moments of the clips (features mapped back to template
// postures with `map`).
StyleMoments FitAngleMoments(const std::vector<FeatureClip>& clips, const FeatureMap& map,
                             int num_characters, int num_classes);

// The joint-angle transfer of one clip of template postures (#frames by 34)
// from character src to tgt: each joint angle a (unwrapped over the clip)
// becomes mu + (a_tgt - a_src) + (a - mu) exp(b_tgt - b_src), mu its clip
// mean; bone lengths per frame are the source's. Returns template postures.
Eigen::MatrixXd TransferAngles(const Eigen::MatrixXd& postures, const StyleMoments& m, int src, int tgt);

// Moments of the NNSF codes: codes[c] holds character c's codes (#frames by
// k), its clips' rows stacked in input order (as TrainFactors stacks them).
StyleMoments FitCodeMoments(const std::vector<FeatureClip>& clips,
                            const std::vector<Eigen::MatrixXd>& codes, int num_characters,
                            int num_classes);

// The code-moment transfer of one clip's codes (#frames by k): each
// component's clip mean and spread moved by the characters' offsets, then
// negatives set to 0 and rows renormalized (codes are non-negative unit
// rows, Algorithm 1 lines 2-3).
Eigen::MatrixXd TransferCodeMoments(const Eigen::MatrixXd& codes, const StyleMoments& m, int src, int tgt);

// Tempo, feature moments and joint-angle moments of the clips.
StyleStatistics FitStyleStatistics(const std::vector<FeatureClip>& clips, const FeatureMap& map,
                                   int num_characters, int num_classes);

}  // namespace toonstyle::style
