// Two-step ARAP (core/deform/arap.h): known answers (a rigid handle motion
// gives the rigid result), the energy property of step 2, handle embedding
// and snapping, and bad inputs.
#include "core/deform/arap.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

namespace toonstyle::deform {
namespace {

using ::testing::HasSubstr;

constexpr double kRigidTol = 1e-6;     // px, on a mesh ~100 px across
constexpr double kEnergySlack = 1e-9;  // relative

struct Grid {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
};

// nx by ny cells of `cell` px, two triangles each, counter-clockwise in
// (x, y) coordinates.
Grid MakeGrid(int nx, int ny, double cell) {
  Grid g;
  g.V.resize((nx + 1) * (ny + 1), 2);
  for (int y = 0; y <= ny; ++y) {
    for (int x = 0; x <= nx; ++x) g.V.row(y * (nx + 1) + x) << x * cell, y * cell;
  }
  g.F.resize(2 * nx * ny, 3);
  int f = 0;
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) {
      const int a = y * (nx + 1) + x, b = a + 1, c = a + nx + 1, d = c + 1;
      g.F.row(f++) << a, b, d;
      g.F.row(f++) << a, d, c;
    }
  }
  return g;
}

Eigen::MatrixXd Handles() {
  Eigen::MatrixXd h(4, 2);
  h << 5, 5, 95, 7, 50, 40, 12, 58;
  return h;
}

Eigen::MatrixXd Rigid(const Eigen::MatrixXd& p, double angle, const Eigen::Vector2d& t) {
  Eigen::Matrix2d r;
  r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  return ((p * r.transpose()).rowwise() + t.transpose()).eval();
}

TEST(Arap, RigidHandleMotionGivesTheRigidResult) {
  const Grid g = MakeGrid(10, 6, 10);
  ArapData data;
  ASSERT_TRUE(ArapPrecompute(g.V, g.F, Handles(), {}, &data).ok());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), shift(-200, 200);
  for (int trial = 0; trial < 50; ++trial) {
    const double a = angle(rng);
    const Eigen::Vector2d t(shift(rng), shift(rng));
    Eigen::MatrixXd out;
    ArapSolveInfo info;
    ASSERT_TRUE(ArapSolve(data, Rigid(Handles(), a, t), &out, &info).ok());
    EXPECT_LT((out - Rigid(g.V, a, t)).cwiseAbs().maxCoeff(), kRigidTol) << "trial " << trial;
    EXPECT_LT(info.step2_energy, 1e-12);
    EXPECT_LT(info.handle_error, kRigidTol);
  }
}

TEST(Arap, StepTwoNeverRaisesItsEnergyAndHandlesAreMet) {
  const Grid g = MakeGrid(12, 8, 8);
  ArapData data;
  ASSERT_TRUE(ArapPrecompute(g.V, g.F, Handles(), {}, &data).ok());
  std::mt19937 rng(11);
  std::normal_distribution<double> jitter(0, 15);
  for (int trial = 0; trial < 500; ++trial) {
    Eigen::MatrixXd targets = Handles();
    for (Eigen::Index i = 0; i < targets.size(); ++i) targets.data()[i] += jitter(rng);
    Eigen::MatrixXd out;
    ArapSolveInfo info;
    ASSERT_TRUE(ArapSolve(data, targets, &out, &info).ok());
    EXPECT_LE(info.step2_energy, info.step2_energy_before * (1 + kEnergySlack) + 1e-12) << "trial " << trial;
    // Soft constraints with w = 1000: handles are met to a small fraction of
    // how far they were moved.
    EXPECT_LT(info.handle_error, 0.5) << "trial " << trial;
  }
}

TEST(Arap, StepOneAloneKeepsASimilarityExactly) {
  // A uniformly scaled handle set: step 1 (scale-free) reproduces the scaled
  // mesh; step 2 then brings back the rest size between the handles.
  const Grid g = MakeGrid(10, 6, 10);
  ArapData data;
  ASSERT_TRUE(ArapPrecompute(g.V, g.F, Handles(), {}, &data).ok());
  Eigen::MatrixXd out;
  ASSERT_TRUE(ArapSolve(data, 2.0 * Handles(), &out, nullptr, /*step1_only=*/true).ok());
  EXPECT_LT((out - 2.0 * g.V).cwiseAbs().maxCoeff(), kRigidTol);
}

TEST(Arap, SolvesAreRepeatableAndSafeFromSeveralThreads) {
  const Grid g = MakeGrid(10, 6, 10);
  ArapData data;
  ASSERT_TRUE(ArapPrecompute(g.V, g.F, Handles(), {}, &data).ok());
  Eigen::MatrixXd targets = Handles();
  targets(2, 1) += 30;
  Eigen::MatrixXd first;
  ASSERT_TRUE(ArapSolve(data, targets, &first).ok());
  std::vector<Eigen::MatrixXd> outs(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) threads.emplace_back([&, t] { (void)ArapSolve(data, targets, &outs[t]); });
  for (auto& t : threads) t.join();
  for (const auto& o : outs) EXPECT_TRUE(o == first);
}

TEST(EmbedPoints, InsidePointsKeepTheirPositionAndNearOnesSnap) {
  const Grid g = MakeGrid(4, 4, 10);
  Eigen::MatrixXd pts(3, 2);
  pts << 13, 27, 40, 40, 41.5, 20;  // inside, on a corner, 1.5 px outside
  std::vector<MeshPoint> out;
  std::vector<int> snapped;
  ASSERT_TRUE(EmbedPoints(g.V, g.F, pts, 2.0, &out, &snapped).ok());
  ASSERT_EQ(out.size(), 3u);
  EXPECT_LT((PointOn(g.V, g.F, out[0]) - Eigen::Vector2d(13, 27)).norm(), 1e-12);
  EXPECT_LT((PointOn(g.V, g.F, out[1]) - Eigen::Vector2d(40, 40)).norm(), 1e-12);
  EXPECT_LT((PointOn(g.V, g.F, out[2]) - Eigen::Vector2d(40, 20)).norm(), 1e-12);
  EXPECT_EQ(snapped, std::vector<int>({2}));
  const absl::Status far = EmbedPoints(g.V, g.F, pts, 1.0, &out, &snapped);
  ASSERT_FALSE(far.ok());
  EXPECT_THAT(std::string(far.message()), HasSubstr("handle 2"));
}

TEST(Arap, BadInputsAreClearErrors) {
  const Grid g = MakeGrid(3, 3, 10);
  ArapData data;
  auto message = [&](const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& h) {
    const absl::Status s = ArapPrecompute(V, F, h, {}, &data);
    EXPECT_FALSE(s.ok());
    return std::string(s.message());
  };
  Eigen::MatrixXi bad_index = g.F;
  bad_index(0, 0) = 99;
  EXPECT_THAT(message(g.V, bad_index, Handles().topRows(2) / 4), HasSubstr("index"));
  Eigen::MatrixXd flat = g.V;
  flat.row(1) = flat.row(0);  // triangle 0 collapses
  EXPECT_THAT(message(flat, g.F, Handles().topRows(2) / 4), HasSubstr("degenerate"));
  Eigen::MatrixXd one(1, 2);
  one << 5, 5;
  EXPECT_THAT(message(g.V, g.F, one), HasSubstr("two handles"));
  Eigen::MatrixXd far(2, 2);
  far << 5, 5, 500, 5;
  EXPECT_THAT(message(g.V, g.F, far), HasSubstr("handle 1"));
  Eigen::MatrixXd nan = g.V;
  nan(3, 1) = std::nan("");
  EXPECT_THAT(message(nan, g.F, Handles().topRows(2) / 4), HasSubstr("non-finite"));
  ASSERT_TRUE(ArapPrecompute(g.V, g.F, Handles().topRows(2) / 4, {}, &data).ok());
  Eigen::MatrixXd out;
  Eigen::MatrixXd targets = Handles().topRows(2);
  targets(1, 0) = std::nan("");
  EXPECT_THAT(std::string(ArapSolve(data, targets, &out).message()), HasSubstr("handle 1"));
  EXPECT_FALSE(ArapSolve(data, Handles(), &out).ok());  // 4 targets for 2 handles
  ArapOptions o;
  o.handle_weight = -1;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("handle_weight"));
}

}  // namespace
}  // namespace toonstyle::deform
