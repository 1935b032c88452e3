// Clip-level descriptors and the Frechet distance between Gaussians
// (evaluation.md "Style translation": style / content recognition of whole
// clips and an FMD-like score, the motion analogue of FID, Heusel et al.
// 2017).
//
// ClipDescriptor turns a #frames by 34 clip in template space (posture rows
// [x^1, y^1, ..., x^17, y^17], joint order of core/skeleton/joints.h) into a
// fixed-length vector of kDescriptorDim (91) numbers, in this order:
//   [0, 34)   mean posture (per coordinate);
//   [34, 68)  standard deviation of each coordinate over the clip (1/n);
//   [68, 85)  mean speed of each joint, |p_t - p_{t-1}| * fps, in template
//             units per second (0 for a single frame);
//   [85, 89)  dominant frequency in Hz of l_wrist, r_wrist, l_ankle, r_ankle
//             relative to the pelvis (kFrequencyJoints order);
//   [89, 91)  mean velocity (x, y) of the root (pelvis) trajectory, in
//             template units per second: where the body travels (walk vs
//             walk-back vs side steps); 0 when no root trajectory is given.
// The frequency is the inverse of the lag of the highest peak of the
// (biased) autocorrelation of the centred 2-D trajectory, searched from the
// first zero crossing up to half the clip, refined by a parabola through the
// peak and its neighbours; 0 when the joint does not move or no peak exists.
// The biased estimate decays with the lag, so the first period beats its
// multiples. No FFT, so short clips need no padding or windowing choices.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <array>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/skeleton/joints.h"

namespace toonstyle::eval {

// Joints whose pelvis-relative motion frequency ends the descriptor.
inline constexpr std::array<Joint, 4> kFrequencyJoints = {
    Joint::kLWrist, Joint::kRWrist, Joint::kLAnkle, Joint::kRAnkle};

inline constexpr int kDescriptorMeanOffset = 0;
inline constexpr int kDescriptorStdOffset = kFeatureDim;
inline constexpr int kDescriptorSpeedOffset = 2 * kFeatureDim;
inline constexpr int kDescriptorFrequencyOffset = 2 * kFeatureDim + kNumJoints;
inline constexpr int kDescriptorRootOffset =
    kDescriptorFrequencyOffset + static_cast<int>(kFrequencyJoints.size());
inline constexpr int kDescriptorDim = kDescriptorRootOffset + 2;

// Descriptor of one clip (layout above). Errors: not 34 columns, no frames,
// fps <= 0 or not finite, a non-finite entry (frame and column named).
// `root` (optional): #frames by 2 pelvis trajectory in template units.
absl::StatusOr<Eigen::VectorXd> ClipDescriptor(const Eigen::MatrixXd& frames,
                                               double fps,
                                               const Eigen::MatrixXd* root = nullptr);

// Dominant frequency in Hz of a #frames by c trajectory (centred, summed
// over the c columns), as used for the descriptor's last entries.
double DominantFrequency(const Eigen::MatrixXd& trajectory, double fps);

struct GaussianStatsOptions {
  // Added to the covariance diagonal, so a few samples in many dimensions
  // still give a well-conditioned matrix; 0 keeps the plain estimate.
  double ridge = 0.0;
};

// Mean and covariance of a sample set.
struct Gaussian {
  Eigen::VectorXd mean;        // dim
  Eigen::MatrixXd covariance;  // dim by dim, symmetric positive semi-definite
};

// Mean and unbiased (1/(n-1)) covariance of #samples by dim samples (one
// sample gives a zero covariance), plus the ridge. Errors: no samples, a
// non-finite entry, a negative ridge.
absl::StatusOr<Gaussian> GaussianStats(const Eigen::MatrixXd& samples,
                                       const GaussianStatsOptions& options = {});

// Frechet (2-Wasserstein) distance between N(mu1, S1) and N(mu2, S2):
//   |mu1 - mu2|^2 + tr(S1 + S2 - 2 (S1^1/2 S2 S1^1/2)^1/2),
// with square roots from symmetric eigen-decompositions (tiny negative
// eigenvalues from rounding clamped to 0). It is a squared distance, as FID
// reports. Errors: mismatched sizes, non-finite entries, a covariance that is
// not square or clearly not positive semi-definite.
absl::StatusOr<double> FrechetDistance(const Eigen::VectorXd& mu1,
                                       const Eigen::MatrixXd& s1,
                                       const Eigen::VectorXd& mu2,
                                       const Eigen::MatrixXd& s2);
absl::StatusOr<double> FrechetDistance(const Gaussian& g1, const Gaussian& g2);

}  // namespace toonstyle::eval
