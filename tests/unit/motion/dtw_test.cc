// Tests for core/motion/dtw.h: known answers (self, time stretch, a 3 x 3 grid
// worked by hand), the band constraint, seeded properties and errors.
#include "core/motion/dtw.h"

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace toonstyle::motion {
namespace {

using ::testing::HasSubstr;
using Path = std::vector<std::pair<int, int>>;

constexpr double kTol = 1e-12;

// Uniform values from mt19937's raw output (portable, unlike distributions).
Eigen::MatrixXd RandomClip(int frames, uint32_t seed, int cols = 34) {
  std::mt19937 rng(seed);
  Eigen::MatrixXd m(frames, cols);
  for (int i = 0; i < frames; ++i) {
    for (int c = 0; c < cols; ++c) m(i, c) = rng() / 4294967296.0;
  }
  return m;
}

// A clip whose 17 joints all sit at (x[i], 0) in frame i.
Eigen::MatrixXd LineClip(const std::vector<double>& x) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(static_cast<int>(x.size()), 34);
  for (size_t i = 0; i < x.size(); ++i) {
    for (int j = 0; j < 17; ++j) m(static_cast<int>(i), 2 * j) = x[i];
  }
  return m;
}

bool IsValidPath(const Path& p, int n, int m) {
  if (p.empty() || p.front() != std::make_pair(0, 0) ||
      p.back() != std::make_pair(n - 1, m - 1)) {
    return false;
  }
  for (size_t s = 1; s < p.size(); ++s) {
    const int di = p[s].first - p[s - 1].first;
    const int dj = p[s].second - p[s - 1].second;
    if (di < 0 || dj < 0 || di > 1 || dj > 1 || di + dj == 0) return false;
  }
  return true;
}

TEST(Dtw, ClipWithItselfHasZeroCostAndDiagonalPath) {
  const Eigen::MatrixXd a = RandomClip(25, 7);
  absl::StatusOr<DtwResult> r = Dtw(a, a);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->total_cost, 0.0, kTol);
  EXPECT_NEAR(r->mean_cost, 0.0, kTol);
  ASSERT_EQ(r->path.size(), 25u);
  for (int i = 0; i < 25; ++i) EXPECT_EQ(r->path[i], std::make_pair(i, i));
}

TEST(Dtw, TimeStretchedCopyHasZeroCostAndResamplesBack) {
  const Eigen::MatrixXd a = RandomClip(15, 11);
  Eigen::MatrixXd b(30, 34);
  for (int i = 0; i < 15; ++i) b.row(2 * i) = b.row(2 * i + 1) = a.row(i);
  absl::StatusOr<DtwResult> r = Dtw(a, b);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->total_cost, 0.0, kTol);
  EXPECT_TRUE(IsValidPath(r->path, 15, 30));
  const Path pairs = AlignedPairs(r->path);
  ASSERT_EQ(pairs.size(), 15u);
  for (int i = 0; i < 15; ++i) {
    EXPECT_EQ(pairs[i].first, i);
    EXPECT_EQ(pairs[i].second / 2, i);  // one of frame i's two copies
  }
  absl::StatusOr<Eigen::MatrixXd> resampled = ResampleOnto(b, r->path);
  ASSERT_TRUE(resampled.ok()) << resampled.status();
  EXPECT_TRUE(resampled->isApprox(a));
}

// Costs |a_i - b_j| for a = (0, 1, 2), b = (0, 2, 2):
//   0 2 2        accumulated: 0 2 4
//   1 1 1                     1 1 2
//   2 0 0                     3 1 1
// The best path is the diagonal (0 + 1 + 0 = 1); (1,1) -> (2,1) -> (2,2)
// ties with it and loses to the diagonal preference.
TEST(Dtw, HandComputedThreeByThree) {
  absl::StatusOr<DtwResult> r = Dtw(LineClip({0, 1, 2}), LineClip({0, 2, 2}));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->total_cost, 1.0, kTol);
  EXPECT_NEAR(r->mean_cost, 1.0 / 3.0, kTol);
  EXPECT_EQ(r->path, (Path{{0, 0}, {1, 1}, {2, 2}}));
}

TEST(Dtw, FrameCostIsMeanOverJoints) {
  const Eigen::MatrixXd a = Eigen::MatrixXd::Zero(1, 34);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(1, 34);
  b(0, 0) = 3.0, b(0, 1) = 4.0;  // joint 0 moved by 5, the others not
  absl::StatusOr<DtwResult> r = Dtw(a, b);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->total_cost, 5.0 / 17.0, kTol);
}

TEST(Dtw, ZeroBandForcesDiagonalOnShiftedClip) {
  // b is a delayed by 3 frames: the free path absorbs the delay.
  std::vector<double> xa, xb;
  for (int i = 0; i < 20; ++i) {
    xa.push_back(std::sin(0.4 * i));
    xb.push_back(std::sin(0.4 * std::max(0, i - 3)));
  }
  const Eigen::MatrixXd a = LineClip(xa), b = LineClip(xb);
  absl::StatusOr<DtwResult> free_path = Dtw(a, b);
  absl::StatusOr<DtwResult> diagonal = Dtw(a, b, {.band = 0});
  absl::StatusOr<DtwResult> narrow = Dtw(a, b, {.band = 1});
  absl::StatusOr<DtwResult> wide = Dtw(a, b, {.band = 19});
  ASSERT_TRUE(free_path.ok() && diagonal.ok() && narrow.ok() && wide.ok());
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(diagonal->path[i], std::make_pair(i, i));
  }
  double expected = 0.0;
  for (int i = 0; i < 20; ++i) expected += std::abs(xa[i] - xb[i]);
  EXPECT_NEAR(diagonal->total_cost, expected, 1e-9);
  for (const auto& [i, j] : narrow->path) EXPECT_LE(std::abs(i - j), 1);
  EXPECT_LT(free_path->total_cost, narrow->total_cost);
  EXPECT_LE(narrow->total_cost, diagonal->total_cost);
  EXPECT_NEAR(wide->total_cost, free_path->total_cost, kTol);
}

TEST(Dtw, ZeroBandStillFindsPathForUnequalLengths) {
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{
           {5, 23}, {23, 5}, {7, 8}, {1, 9}, {9, 1}}) {
    absl::StatusOr<DtwResult> r =
        Dtw(RandomClip(n, 3), RandomClip(m, 4), {.band = 0});
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(std::isfinite(r->total_cost)) << n << "x" << m;
    EXPECT_TRUE(IsValidPath(r->path, n, m)) << n << "x" << m;
  }
}

TEST(Dtw, SeededPropertiesHold) {
  // Symmetric in its arguments, never above a banded path (every band admits
  // one), and the reported cost is the cost of the reported path.
  for (uint32_t seed = 0; seed < 200; ++seed) {
    const int n = 1 + static_cast<int>(seed % 13);
    const int m = 1 + static_cast<int>((seed * 7) % 17);
    const Eigen::MatrixXd a = RandomClip(n, 2 * seed, 6);
    const Eigen::MatrixXd b = RandomClip(m, 2 * seed + 1, 6);
    absl::StatusOr<DtwResult> ab = Dtw(a, b);
    absl::StatusOr<DtwResult> ba = Dtw(b, a);
    absl::StatusOr<DtwResult> banded =
        Dtw(a, b, {.band = static_cast<int>(seed % 4)});
    ASSERT_TRUE(ab.ok() && ba.ok() && banded.ok());
    ASSERT_TRUE(IsValidPath(ab->path, n, m));
    ASSERT_TRUE(IsValidPath(banded->path, n, m));
    EXPECT_NEAR(ab->total_cost, ba->total_cost, 1e-9);
    EXPECT_LE(ab->total_cost, banded->total_cost + 1e-9);
    absl::StatusOr<double> mean = MeanJointError(a, b, ab->path);
    ASSERT_TRUE(mean.ok());
    EXPECT_NEAR(*mean, ab->mean_cost, 1e-9);
  }
}

TEST(Dtw, RejectsBadInput) {
  const Eigen::MatrixXd a = RandomClip(4, 1);
  EXPECT_FALSE(Dtw(Eigen::MatrixXd(0, 34), a).ok());
  EXPECT_FALSE(Dtw(a, RandomClip(4, 2, 32)).ok());
  EXPECT_FALSE(Dtw(RandomClip(4, 2, 33), RandomClip(4, 2, 33)).ok());
  Eigen::MatrixXd bad = a;
  bad(2, 5) = std::nan("");
  absl::StatusOr<DtwResult> r = Dtw(a, bad);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr("frame 2 column 5"));
  EXPECT_FALSE(Dtw(a, a, {.band = -2}).ok());
}

TEST(Dtw, RejectsGridOverCellLimit) {
  const Eigen::MatrixXd a = Eigen::MatrixXd::Zero(8000, 34);
  absl::StatusOr<DtwResult> r = Dtw(a, a);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(r.status().message(), HasSubstr("limit"));
}

TEST(Dtw, MeanJointErrorRejectsBadPaths) {
  const Eigen::MatrixXd a = RandomClip(3, 1), b = RandomClip(4, 2);
  EXPECT_FALSE(MeanJointError(a, b, {}).ok());
  EXPECT_FALSE(MeanJointError(a, b, {{0, 0}, {3, 3}}).ok());
  EXPECT_FALSE(MeanJointError(a, RandomClip(4, 2, 32), {{0, 0}}).ok());
  EXPECT_FALSE(ResampleOnto(b, {{0, 0}, {1, 9}}).ok());
}

}  // namespace
}  // namespace toonstyle::motion
