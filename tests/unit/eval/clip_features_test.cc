// Tests for core/eval/clip_features.h: the descriptor on a static clip and
// on sinusoids of known frequency, the root velocity entries, Gaussian
// statistics, and the Frechet distance against closed forms and a shared
// rotation.
#include "core/eval/clip_features.h"

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/QR>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace toonstyle::eval {
namespace {

constexpr double kTol = 1e-9;
constexpr double kPi = std::numbers::pi;

double Uniform(std::mt19937* rng) { return (*rng)() / 4294967296.0; }

Eigen::MatrixXd RandomMatrix(int rows, int cols, uint32_t seed) {
  std::mt19937 rng(seed);
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int c = 0; c < cols; ++c) m(i, c) = 2.0 * Uniform(&rng) - 1.0;
  }
  return m;
}

Eigen::MatrixXd RandomSpd(int dim, uint32_t seed) {
  const Eigen::MatrixXd a = RandomMatrix(dim, dim, seed);
  return a * a.transpose() + 0.1 * Eigen::MatrixXd::Identity(dim, dim);
}

// A still posture: joint j at (j, 2j).
Eigen::RowVectorXd Posture() {
  Eigen::RowVectorXd p(34);
  for (int j = 0; j < 17; ++j) p(2 * j) = j, p(2 * j + 1) = 2.0 * j;
  return p;
}

// The posture with both wrists swinging along x at f Hz with amplitude amp.
Eigen::MatrixXd WristSwing(int frames, double fps, double f, double amp) {
  Eigen::MatrixXd clip = Posture().replicate(frames, 1);
  for (int t = 0; t < frames; ++t) {
    const double dx = amp * std::sin(2.0 * kPi * f * t / fps);
    clip(t, 2 * Index(Joint::kLWrist)) += dx;
    clip(t, 2 * Index(Joint::kRWrist)) += dx;
  }
  return clip;
}

TEST(ClipDescriptor, StaticClipHasNoMotion) {
  const Eigen::MatrixXd clip = Posture().replicate(40, 1);
  absl::StatusOr<Eigen::VectorXd> d = ClipDescriptor(clip, 30.0);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->size(), kDescriptorDim);
  EXPECT_TRUE(d->segment(kDescriptorMeanOffset, 34).isApprox(
      Posture().transpose()));
  EXPECT_NEAR(d->segment(kDescriptorStdOffset, 34).norm(), 0.0, kTol);
  EXPECT_NEAR(d->segment(kDescriptorSpeedOffset, 17).norm(), 0.0, kTol);
  EXPECT_NEAR(d->segment(kDescriptorFrequencyOffset, 4).norm(), 0.0, kTol);
}

TEST(ClipDescriptor, SinusoidFrequencyIsFound) {
  struct Case { double fps, f; int frames; };
  for (const Case& c : {Case{30.0, 2.0, 120}, Case{60.0, 1.3, 300},
                        Case{24.0, 0.7, 200}, Case{120.0, 3.1, 240}}) {
    absl::StatusOr<Eigen::VectorXd> d =
        ClipDescriptor(WristSwing(c.frames, c.fps, c.f, 0.3), c.fps);
    ASSERT_TRUE(d.ok()) << d.status();
    const Eigen::VectorXd freq = d->segment(kDescriptorFrequencyOffset, 4);
    EXPECT_NEAR(freq(0), c.f, 0.03 * c.f) << c.fps << " fps, " << c.f << " Hz";
    EXPECT_NEAR(freq(1), c.f, 0.03 * c.f) << c.fps << " fps, " << c.f << " Hz";
    EXPECT_EQ(freq(2), 0.0);  // ankles still
    EXPECT_EQ(freq(3), 0.0);
  }
}

TEST(ClipDescriptor, SpeedAndSpreadOfSinusoidMatchClosedForm) {
  // |d/dt A sin(2 pi f t)| averages 4 A f over whole cycles; the standard
  // deviation of A sin is A / sqrt(2).
  const double fps = 120.0, f = 2.0, amp = 0.3;
  absl::StatusOr<Eigen::VectorXd> d =
      ClipDescriptor(WristSwing(241, fps, f, amp), fps);
  ASSERT_TRUE(d.ok()) << d.status();
  const int wrist = Index(Joint::kLWrist);
  EXPECT_NEAR((*d)(kDescriptorSpeedOffset + wrist), 4.0 * amp * f, 0.01);
  EXPECT_NEAR((*d)(kDescriptorStdOffset + 2 * wrist), amp / std::sqrt(2.0),
              0.01);
  EXPECT_NEAR((*d)(kDescriptorSpeedOffset + Index(Joint::kHead)), 0.0, kTol);
}

TEST(ClipDescriptor, WholeBodySwayIsNotALimbFrequency) {
  // Every joint, pelvis included, moves together: pelvis-relative limbs stay.
  Eigen::MatrixXd clip = Posture().replicate(120, 1);
  for (int t = 0; t < 120; ++t) {
    for (int j = 0; j < 17; ++j) clip(t, 2 * j) += std::sin(2 * kPi * t / 15.0);
  }
  absl::StatusOr<Eigen::VectorXd> d = ClipDescriptor(clip, 30.0);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_NEAR(d->segment(kDescriptorFrequencyOffset, 4).norm(), 0.0, kTol);
  EXPECT_GT((*d)(kDescriptorSpeedOffset), 1.0);  // but the pelvis does move
}

TEST(ClipDescriptor, RejectsBadInput) {
  EXPECT_FALSE(ClipDescriptor(Eigen::MatrixXd::Zero(10, 33), 30.0).ok());
  EXPECT_FALSE(ClipDescriptor(Eigen::MatrixXd::Zero(0, 34), 30.0).ok());
  EXPECT_FALSE(ClipDescriptor(Eigen::MatrixXd::Zero(10, 34), 0.0).ok());
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(10, 34);
  bad(4, 7) = INFINITY;
  absl::StatusOr<Eigen::VectorXd> d = ClipDescriptor(bad, 30.0);
  ASSERT_FALSE(d.ok());
  EXPECT_THAT(d.status().message(), ::testing::HasSubstr("row 4 column 7"));
}

// A root moving at (vx, vy) template units per second, from (x0, y0).
Eigen::MatrixXd LinearRoot(int frames, double fps, double vx, double vy,
                           double x0 = 0.0, double y0 = 0.0) {
  Eigen::MatrixXd root(frames, 2);
  for (int t = 0; t < frames; ++t) {
    root(t, 0) = x0 + vx * t / fps;
    root(t, 1) = y0 + vy * t / fps;
  }
  return root;
}

TEST(ClipDescriptor, RootVelocityIsTravelOverDuration) {
  ASSERT_EQ(kDescriptorDim, 91);
  ASSERT_EQ(kDescriptorRootOffset, 89);
  struct Case { int frames; double fps, vx, vy; };
  for (const Case& c : {Case{40, 30.0, 0.8, 0.0}, Case{61, 60.0, -0.3, 0.25},
                        Case{2, 24.0, 1.5, -2.0}, Case{100, 120.0, 0.0, 0.0}}) {
    const Eigen::MatrixXd clip = WristSwing(c.frames, c.fps, 1.0, 0.2);
    const Eigen::MatrixXd root = LinearRoot(c.frames, c.fps, c.vx, c.vy, 0.4, -0.7);
    absl::StatusOr<Eigen::VectorXd> d = ClipDescriptor(clip, c.fps, &root);
    ASSERT_TRUE(d.ok()) << d.status();
    ASSERT_EQ(d->size(), 91);
    EXPECT_NEAR((*d)(kDescriptorRootOffset), c.vx, 1e-12) << c.frames << " frames";
    EXPECT_NEAR((*d)(kDescriptorRootOffset + 1), c.vy, 1e-12) << c.frames << " frames";
    // The rest of the descriptor does not depend on the root.
    absl::StatusOr<Eigen::VectorXd> without = ClipDescriptor(clip, c.fps);
    ASSERT_TRUE(without.ok()) << without.status();
    EXPECT_TRUE(d->head(kDescriptorRootOffset) == without->head(kDescriptorRootOffset));
  }
  // Only travel counts: a root that goes out and comes back has mean velocity 0.
  Eigen::MatrixXd round_trip(21, 2);
  for (int t = 0; t < 21; ++t) round_trip(t, 0) = 1.0 - std::abs(t - 10) / 10.0, round_trip(t, 1) = 0;
  absl::StatusOr<Eigen::VectorXd> d =
      ClipDescriptor(Posture().replicate(21, 1), 30.0, &round_trip);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_NEAR(d->segment(kDescriptorRootOffset, 2).norm(), 0.0, kTol);
}

TEST(ClipDescriptor, NoRootGivesZeroVelocity) {
  const Eigen::MatrixXd clip = WristSwing(30, 30.0, 1.0, 0.2);
  absl::StatusOr<Eigen::VectorXd> d = ClipDescriptor(clip, 30.0);
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->size(), kDescriptorDim);
  EXPECT_EQ((*d)(kDescriptorRootOffset), 0.0);
  EXPECT_EQ((*d)(kDescriptorRootOffset + 1), 0.0);
  const Eigen::MatrixXd empty;
  d = ClipDescriptor(clip, 30.0, &empty);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->segment(kDescriptorRootOffset, 2).norm(), 0.0);
  d = ClipDescriptor(clip, 30.0, nullptr);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->segment(kDescriptorRootOffset, 2).norm(), 0.0);
  // One frame: no duration, no velocity.
  const Eigen::MatrixXd one_root = LinearRoot(1, 30.0, 1.0, 1.0, 0.5, 0.5);
  d = ClipDescriptor(clip.topRows(1), 30.0, &one_root);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->segment(kDescriptorRootOffset, 2).norm(), 0.0);
}

TEST(ClipDescriptor, RejectsARootOfTheWrongShape) {
  const Eigen::MatrixXd clip = WristSwing(30, 30.0, 1.0, 0.2);
  for (const Eigen::MatrixXd& root :
       {LinearRoot(29, 30.0, 1.0, 0.0), LinearRoot(31, 30.0, 1.0, 0.0),
        Eigen::MatrixXd(Eigen::MatrixXd::Zero(30, 3)), Eigen::MatrixXd(Eigen::MatrixXd::Zero(30, 1))}) {
    absl::StatusOr<Eigen::VectorXd> d = ClipDescriptor(clip, 30.0, &root);
    ASSERT_FALSE(d.ok()) << root.rows() << " by " << root.cols();
    EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(d.status().message(), ::testing::HasSubstr("root"));
  }
  Eigen::MatrixXd nan_root = LinearRoot(30, 30.0, 1.0, 0.0);
  nan_root(12, 1) = NAN;
  absl::StatusOr<Eigen::VectorXd> d = ClipDescriptor(clip, 30.0, &nan_root);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(GaussianStats, MatchesHandComputedMoments) {
  Eigen::MatrixXd x(3, 2);
  x << 1, 0,
       2, 2,
       3, 4;
  absl::StatusOr<Gaussian> g = GaussianStats(x);
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_TRUE(g->mean.isApprox(Eigen::Vector2d(2, 2)));
  Eigen::Matrix2d expected;
  expected << 1, 2,
              2, 4;
  EXPECT_TRUE(g->covariance.isApprox(expected));
  absl::StatusOr<Gaussian> ridged = GaussianStats(x, {.ridge = 0.5});
  ASSERT_TRUE(ridged.ok());
  EXPECT_TRUE(ridged->covariance.isApprox(
      expected + 0.5 * Eigen::Matrix2d::Identity()));
  absl::StatusOr<Gaussian> one = GaussianStats(x.topRows(1), {.ridge = 0.5});
  ASSERT_TRUE(one.ok());
  EXPECT_TRUE(one->covariance.isApprox(0.5 * Eigen::Matrix2d::Identity()));
  EXPECT_FALSE(GaussianStats(Eigen::MatrixXd(0, 2)).ok());
  EXPECT_FALSE(GaussianStats(x, {.ridge = -1.0}).ok());
}

TEST(Frechet, IdenticalGaussiansAreAtZero) {
  for (uint32_t seed = 0; seed < 20; ++seed) {
    const Eigen::VectorXd mu = RandomMatrix(6, 1, seed);
    const Eigen::MatrixXd s = RandomSpd(6, seed + 100);
    absl::StatusOr<double> d = FrechetDistance(mu, s, mu, s);
    ASSERT_TRUE(d.ok()) << d.status();
    EXPECT_NEAR(*d, 0.0, 1e-8);
  }
}

TEST(Frechet, OneDimensionalClosedForm) {
  // (mu1 - mu2)^2 + (s1 - s2)^2 with standard deviations s.
  const Eigen::VectorXd mu1 = Eigen::VectorXd::Constant(1, 1.5);
  const Eigen::VectorXd mu2 = Eigen::VectorXd::Constant(1, -0.5);
  const Eigen::MatrixXd v1 = Eigen::MatrixXd::Constant(1, 1, 9.0);   // s = 3
  const Eigen::MatrixXd v2 = Eigen::MatrixXd::Constant(1, 1, 0.25);  // s = .5
  absl::StatusOr<double> d = FrechetDistance(mu1, v1, mu2, v2);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_NEAR(*d, 4.0 + 6.25, kTol);
}

TEST(Frechet, CommutingCovariancesMatchClosedForm) {
  // Diagonal S1, S2: sum over axes of (sqrt(a_i) - sqrt(b_i))^2.
  const Eigen::Vector3d a(4, 1, 0), b(1, 9, 2);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  absl::StatusOr<double> d = FrechetDistance(
      zero, a.asDiagonal().toDenseMatrix(), zero,
      b.asDiagonal().toDenseMatrix());
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_NEAR(*d, 1.0 + 4.0 + 2.0, kTol);
}

TEST(Frechet, InvariantToSharedRotation) {
  for (uint32_t seed = 0; seed < 50; ++seed) {
    const Eigen::MatrixXd q =
        Eigen::HouseholderQR<Eigen::MatrixXd>(RandomMatrix(5, 5, seed))
            .householderQ();
    const Eigen::VectorXd mu1 = RandomMatrix(5, 1, seed + 1);
    const Eigen::VectorXd mu2 = RandomMatrix(5, 1, seed + 2);
    const Eigen::MatrixXd s1 = RandomSpd(5, seed + 3);
    const Eigen::MatrixXd s2 = RandomSpd(5, seed + 4);
    absl::StatusOr<double> d = FrechetDistance(mu1, s1, mu2, s2);
    absl::StatusOr<double> rotated =
        FrechetDistance(q * mu1, q * s1 * q.transpose(), q * mu2,
                        q * s2 * q.transpose());
    absl::StatusOr<double> swapped = FrechetDistance(mu2, s2, mu1, s1);
    ASSERT_TRUE(d.ok() && rotated.ok() && swapped.ok());
    EXPECT_GT(*d, 0.0);
    EXPECT_NEAR(*rotated, *d, 1e-8 * (1.0 + *d));
    EXPECT_NEAR(*swapped, *d, 1e-8 * (1.0 + *d));
  }
}

TEST(Frechet, RejectsBadInput) {
  const Eigen::VectorXd mu = Eigen::VectorXd::Zero(2);
  const Eigen::MatrixXd s = Eigen::MatrixXd::Identity(2, 2);
  EXPECT_FALSE(FrechetDistance(mu, s, Eigen::VectorXd::Zero(3), s).ok());
  EXPECT_FALSE(FrechetDistance(mu, Eigen::MatrixXd::Identity(3, 3), mu, s).ok());
  Eigen::MatrixXd indefinite(2, 2);
  indefinite << 1, 0,
                0, -1;
  EXPECT_FALSE(FrechetDistance(mu, indefinite, mu, s).ok());
  Eigen::VectorXd nan = mu;
  nan(1) = std::nan("");
  EXPECT_FALSE(FrechetDistance(nan, s, mu, s).ok());
}

}  // namespace
}  // namespace toonstyle::eval
