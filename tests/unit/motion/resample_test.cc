// Resampling and smoothing over time (core/motion/resample.h).
#include "core/motion/resample.h"

#include <gtest/gtest.h>

namespace toonstyle::motion {
namespace {

TEST(ResampleLinear, ResampleLinearInterpolatesOverNormalizedTime) {
  Eigen::MatrixXd clip = Eigen::MatrixXd::Zero(3, 34);
  clip.col(0) << 0, 1, 4;
  const Eigen::MatrixXd r = ResampleLinear(clip, 5);
  EXPECT_DOUBLE_EQ(r(1, 0), 0.5);
  EXPECT_DOUBLE_EQ(r(3, 0), 2.5);
  EXPECT_DOUBLE_EQ(r(4, 0), 4.0);
  EXPECT_DOUBLE_EQ(ResampleLinear(clip, 1)(0, 0), 1.0);
}

TEST(SmoothRows, KeepsAConstantSignalConstant) {
  Eigen::MatrixXd m(25, 3);
  m.col(0).setConstant(2.5);
  m.col(1).setConstant(-1.0);
  m.col(2).setConstant(0.0);
  for (double sigma : {0.5, 2.0, 10.0}) {
    const Eigen::MatrixXd s = SmoothRows(m, sigma);
    ASSERT_EQ(s.rows(), 25);
    ASSERT_EQ(s.cols(), 3);
    EXPECT_LT((s - m).cwiseAbs().maxCoeff(), 1e-12) << "sigma " << sigma;
  }
}

TEST(SmoothRows, ReducesTheVarianceOfAlternatingNoise) {
  Eigen::MatrixXd m(40, 2);
  for (int t = 0; t < 40; ++t) {
    m(t, 0) = t % 2 == 0 ? 1.0 : -1.0;
    m(t, 1) = 3.0 + m(t, 0);
  }
  auto variance = [](const Eigen::VectorXd& v) { return (v.array() - v.mean()).square().mean(); };
  const Eigen::MatrixXd s = SmoothRows(m, 2.0);
  EXPECT_NEAR(variance(m.col(0)), 1.0, 1e-12);
  EXPECT_LT(variance(s.col(0)), 0.01 * variance(m.col(0)));
  EXPECT_LT(variance(s.col(1)), 0.01 * variance(m.col(1)));
  EXPECT_NEAR(s.col(1).mean(), 3.0, 0.05);
  // A linear ramp is kept away from the edges (the kernel is symmetric).
  Eigen::MatrixXd ramp(40, 1);
  for (int t = 0; t < 40; ++t) ramp(t, 0) = 0.1 * t;
  const Eigen::MatrixXd r = SmoothRows(ramp, 2.0);
  for (int t = 6; t < 34; ++t) EXPECT_NEAR(r(t, 0), ramp(t, 0), 1e-12) << t;
}

TEST(SmoothRows, NonPositiveSigmaOrOneRowIsTheIdentity) {
  const Eigen::MatrixXd m = Eigen::MatrixXd::Random(10, 3);
  EXPECT_TRUE(SmoothRows(m, 0.0) == m);
  EXPECT_TRUE(SmoothRows(m, -1.0) == m);
  EXPECT_TRUE(SmoothRows(m.topRows(1), 3.0) == m.topRows(1));
}

}  // namespace
}  // namespace toonstyle::motion
