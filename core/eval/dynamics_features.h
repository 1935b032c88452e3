// The second clip descriptor of the style-translation evaluation
// (evaluation.md "a second style classifier on features that no transfer
// sets directly"): how a clip moves, not where its joints are on average or
// how far they swing. Every entry is free of scale (body size, amplitude of a
// coordinate) and of the mean posture, so a transfer that moves per-clip
// means and spreads (the `moments` family) cannot write it; only a change of
// timing, rhythm or coordination moves it.
//
// Input: a #frames by 34 clip (template postures, pelvis-relative), its fps,
// and optionally its #frames by 2 root trajectory. Layout (kDynamicsDim):
//   [0, 45)    velocity spectra: for each of kSpectrumJoints (9) the power of
//              its pelvis-relative 2D velocity in the bands of kBandEdgesHz
//              (5 bands, 0.25-8 Hz, Hann-windowed DFT), normalized to sum 1
//              per joint (uniform when the joint does not move);
//   [45, 54)   activity: each of those joints' share of their total velocity
//              power (sums to 1);
//   [54, 72)   coordination: normalized cross-correlation of the
//              pelvis-relative velocities of six limb pairs (kLimbPairs) at
//              lags -0.2, 0, +0.2 s (sign and phase of the coupling);
//   [72, 102)  angle dynamics: normalized autocorrelation of each of the 15
//              relative bone angles (bone_angles.h) at lags 0.1 and 0.3 s;
//   [102, 104) travel direction: the root's mean velocity divided by its mean
//              speed (a unit-free direction; 0 without a root).
// Lags and bands are in seconds and Hz, so clips of any frame rate compare;
// a lag longer than half the clip gives 0.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <array>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/skeleton/joints.h"

namespace toonstyle::eval {

inline constexpr std::array<Joint, 9> kSpectrumJoints = {
    Joint::kHead,   Joint::kLWrist, Joint::kRWrist, Joint::kLElbow, Joint::kRElbow,
    Joint::kLAnkle, Joint::kRAnkle, Joint::kLKnee,  Joint::kRKnee};
inline constexpr std::array<double, 6> kBandEdgesHz = {0.25, 0.5, 1.0, 2.0, 4.0, 8.0};
inline constexpr std::array<std::pair<Joint, Joint>, 6> kLimbPairs = {{
    {Joint::kLWrist, Joint::kRWrist},
    {Joint::kLAnkle, Joint::kRAnkle},
    {Joint::kLWrist, Joint::kRAnkle},
    {Joint::kRWrist, Joint::kLAnkle},
    {Joint::kLWrist, Joint::kLAnkle},
    {Joint::kRWrist, Joint::kRAnkle},
}};
inline constexpr std::array<double, 3> kCoordinationLagsS = {-0.2, 0.0, 0.2};
inline constexpr std::array<double, 2> kAngleLagsS = {0.1, 0.3};

inline constexpr int kNumBands = static_cast<int>(kBandEdgesHz.size()) - 1;
inline constexpr int kDynSpectrumOffset = 0;
inline constexpr int kDynActivityOffset = kDynSpectrumOffset + 9 * kNumBands;
inline constexpr int kDynCoordinationOffset = kDynActivityOffset + 9;
inline constexpr int kDynAngleOffset = kDynCoordinationOffset + 6 * 3;
inline constexpr int kDynTravelOffset = kDynAngleOffset + 15 * 2;
inline constexpr int kDynamicsDim = kDynTravelOffset + 2;

// Errors: not 34 columns, fewer than 2 frames, fps <= 0 or not finite, a
// non-finite entry, a root of the wrong shape.
absl::StatusOr<Eigen::VectorXd> DynamicsDescriptor(const Eigen::MatrixXd& frames, double fps,
                                                   const Eigen::MatrixXd* root = nullptr);

}  // namespace toonstyle::eval
