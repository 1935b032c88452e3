// Tests for core/eval/lda.h: two classes separated along one axis with a
// large nuisance spread along another (the case LDA exists for), three
// classes, the map of training points, and input errors.
#include "core/eval/lda.h"

#include <cmath>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace toonstyle::eval {
namespace {

using ::testing::HasSubstr;

// n samples per class in 3-D: class c centred at x = 2c - 1 (spread 0.1),
// y a nuisance of spread 10 shared by both classes, z noise of spread 1.
struct Problem {
  Eigen::MatrixXd x;
  std::vector<int> labels;
};

Problem TwoClasses(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Problem p;
  p.x.resize(2 * n, 3);
  for (int i = 0; i < 2 * n; ++i) {
    const int c = i % 2;
    p.x(i, 0) = (2.0 * c - 1.0) + 0.1 * g(rng);
    p.x(i, 1) = 10.0 * g(rng);
    p.x(i, 2) = g(rng);
    p.labels.push_back(c);
  }
  return p;
}

struct Spread {
  std::vector<double> mean;
  double within_sd = 0;  // pooled within-class standard deviation (1/n)
};

Spread ClassSpread(const Eigen::VectorXd& proj, const std::vector<int>& labels, int classes) {
  Spread s;
  s.mean.assign(classes, 0.0);
  std::vector<int> count(classes, 0);
  for (Eigen::Index i = 0; i < proj.size(); ++i) {
    s.mean[labels[i]] += proj(i);
    ++count[labels[i]];
  }
  for (int c = 0; c < classes; ++c) s.mean[c] /= count[c];
  double ss = 0;
  for (Eigen::Index i = 0; i < proj.size(); ++i) ss += std::pow(proj(i) - s.mean[labels[i]], 2);
  s.within_sd = std::sqrt(ss / static_cast<double>(proj.size()));
  return s;
}

TEST(LdaProjection, SeparatesClassesDespiteALargeNuisanceDirection) {
  const Problem p = TwoClasses(100, 1);
  absl::StatusOr<LdaProjection> lda = LdaProjection::Fit(p.x, p.labels);
  ASSERT_TRUE(lda.ok()) << lda.status();
  EXPECT_EQ(lda->dims(), 1);
  EXPECT_EQ(lda->input_dim(), 3);
  const Eigen::MatrixXd proj = lda->Apply(p.x);
  ASSERT_EQ(proj.rows(), 200);
  ASSERT_EQ(proj.cols(), 1);
  const Spread s = ClassSpread(proj.col(0), p.labels, 2);
  EXPECT_GT(std::abs(s.mean[1] - s.mean[0]), 10.0 * s.within_sd)
      << "means " << s.mean[0] << ", " << s.mean[1] << ", within sd " << s.within_sd;
  // Every point is nearer its own class mean than the other's.
  for (int i = 0; i < 200; ++i) {
    const int c = p.labels[i];
    EXPECT_LT(std::abs(proj(i, 0) - s.mean[c]), std::abs(proj(i, 0) - s.mean[1 - c])) << i;
  }
  // The nuisance axis alone would not separate them: raw y spread dwarfs x.
  const Spread raw_y = ClassSpread(p.x.col(1), p.labels, 2);
  EXPECT_LT(std::abs(raw_y.mean[1] - raw_y.mean[0]), raw_y.within_sd);
}

TEST(LdaProjection, ApplyOfATrainingPointReproducesItsTrainingProjection) {
  const Problem p = TwoClasses(30, 2);
  absl::StatusOr<LdaProjection> lda = LdaProjection::Fit(p.x, p.labels, 0.2);
  ASSERT_TRUE(lda.ok()) << lda.status();
  const Eigen::MatrixXd all = lda->Apply(p.x);
  for (int i : {0, 7, 33, 59}) {
    const Eigen::MatrixXd one = lda->Apply(p.x.row(i));
    ASSERT_EQ(one.rows(), 1);
    ASSERT_EQ(one.cols(), 1);
    EXPECT_NEAR(one(0, 0), all(i, 0), 1e-12 * (1 + std::abs(all(i, 0)))) << i;
  }
  // A copy of a training point is at distance 0 from it in LDA space.
  const Eigen::MatrixXd twice = lda->Apply(p.x.topRows(2).replicate(2, 1));
  EXPECT_NEAR((twice.row(0) - twice.row(2)).norm(), 0.0, 1e-12);
  EXPECT_GT((twice.row(0) - twice.row(1)).norm(), 0.1);
}

TEST(LdaProjection, WithLittleShrinkageProjectionHasUnitWithinClassVariance) {
  const Problem p = TwoClasses(200, 3);
  absl::StatusOr<LdaProjection> lda = LdaProjection::Fit(p.x, p.labels, 1e-9);
  ASSERT_TRUE(lda.ok()) << lda.status();
  const Spread s = ClassSpread(lda->Apply(p.x).col(0), p.labels, 2);
  EXPECT_NEAR(s.within_sd, 1.0, 1e-3);
}

TEST(LdaProjection, ThreeClassesGiveTwoDiscriminantDirections) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 60;
  Eigen::MatrixXd x(3 * n, 4);
  std::vector<int> labels;
  const double cx[3] = {0.0, 1.0, 0.0}, cy[3] = {0.0, 0.0, 1.0};
  for (int i = 0; i < 3 * n; ++i) {
    const int c = i % 3;
    // Labels need not be dense: 0, 5, 9.
    labels.push_back(c == 0 ? 0 : (c == 1 ? 5 : 9));
    x(i, 0) = cx[c] + 0.05 * g(rng);
    x(i, 1) = cy[c] + 0.05 * g(rng);
    x(i, 2) = 5.0 * g(rng);
    x(i, 3) = 3.0;  // constant: only centred
  }
  absl::StatusOr<LdaProjection> lda = LdaProjection::Fit(x, labels);
  ASSERT_TRUE(lda.ok()) << lda.status();
  ASSERT_EQ(lda->dims(), 2);
  const Eigen::MatrixXd proj = lda->Apply(x);
  ASSERT_TRUE(proj.allFinite());
  // Nearest class mean in LDA space classifies every training point.
  Eigen::MatrixXd means = Eigen::MatrixXd::Zero(3, 2);
  for (int i = 0; i < 3 * n; ++i) means.row(i % 3) += proj.row(i) / n;
  for (int i = 0; i < 3 * n; ++i) {
    Eigen::Index best = 0;
    (means.rowwise() - proj.row(i)).rowwise().squaredNorm().minCoeff(&best);
    EXPECT_EQ(best, i % 3) << i;
  }
}

TEST(LdaProjection, RejectsBadInput) {
  const Problem p = TwoClasses(10, 5);
  auto code = [](const absl::StatusOr<LdaProjection>& r) { return r.status().code(); };
  constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;

  const std::vector<int> one_label(20, 3);
  absl::StatusOr<LdaProjection> r = LdaProjection::Fit(p.x, one_label);
  EXPECT_EQ(code(r), kInvalid);
  EXPECT_THAT(r.status().message(), HasSubstr("2 distinct labels"));

  std::vector<int> negative = p.labels;
  negative[4] = -1;
  r = LdaProjection::Fit(p.x, negative);
  EXPECT_EQ(code(r), kInvalid);
  EXPECT_THAT(r.status().message(), HasSubstr("sample 4"));

  const std::vector<int> short_labels(p.labels.begin(), p.labels.end() - 1);
  r = LdaProjection::Fit(p.x, short_labels);
  EXPECT_EQ(code(r), kInvalid);
  EXPECT_THAT(r.status().message(), HasSubstr("19 labels for 20 samples"));

  for (double shrinkage : {0.0, -0.1, 1.5, std::nan("")}) {
    r = LdaProjection::Fit(p.x, p.labels, shrinkage);
    EXPECT_EQ(code(r), kInvalid) << shrinkage;
    EXPECT_THAT(r.status().message(), HasSubstr("shrinkage")) << shrinkage;
  }
  EXPECT_TRUE(LdaProjection::Fit(p.x, p.labels, 1.0).ok());

  EXPECT_EQ(code(LdaProjection::Fit(Eigen::MatrixXd(0, 3), {})), kInvalid);
  Eigen::MatrixXd bad = p.x;
  bad(2, 1) = std::nan("");
  EXPECT_EQ(code(LdaProjection::Fit(bad, p.labels)), kInvalid);
}

}  // namespace
}  // namespace toonstyle::eval
