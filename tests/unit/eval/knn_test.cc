// Tests for core/eval/knn.h: neighbours worked by hand, the tie-breaking
// rules, separable data, standardization, stratified and seeded folds, and
// errors.
#include "core/eval/knn.h"

#include <cmath>
#include <random>
#include <set>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace toonstyle::eval {
namespace {

using ::testing::HasSubstr;

double Uniform(std::mt19937* rng) { return (*rng)() / 4294967296.0; }

Eigen::MatrixXd Column(const std::vector<double>& x) {
  Eigen::MatrixXd m(static_cast<int>(x.size()), 1);
  for (size_t i = 0; i < x.size(); ++i) m(static_cast<int>(i), 0) = x[i];
  return m;
}

Eigen::RowVectorXd Point(double x) { return Eigen::RowVectorXd::Constant(1, x); }

// Two classes of `per_class` points in `dim` dimensions: unit-cube noise
// around centres `gap` apart along every axis.
void Blobs(int per_class, int dim, double gap, uint32_t seed,
           Eigen::MatrixXd* x, std::vector<int>* y) {
  std::mt19937 rng(seed);
  *x = Eigen::MatrixXd(2 * per_class, dim);
  y->clear();
  for (int i = 0; i < 2 * per_class; ++i) {
    const int label = i % 2;
    for (int c = 0; c < dim; ++c) (*x)(i, c) = label * gap + Uniform(&rng);
    y->push_back(label);
  }
}

TEST(Knn, HandExampleHasKnownNeighbours) {
  // 0, 1 are class 0; 5, 6, 7 are class 1.
  absl::StatusOr<KnnClassifier> k1 =
      KnnClassifier::Fit(Column({0, 1, 5, 6, 7}), {0, 0, 1, 1, 1}, 1);
  absl::StatusOr<KnnClassifier> k3 =
      KnnClassifier::Fit(Column({0, 1, 5, 6, 7}), {0, 0, 1, 1, 1}, 3);
  absl::StatusOr<KnnClassifier> k5 =
      KnnClassifier::Fit(Column({0, 1, 5, 6, 7}), {0, 0, 1, 1, 1}, 5);
  ASSERT_TRUE(k1.ok() && k3.ok() && k5.ok());
  EXPECT_EQ(k1->Predict(Point(2.9)), 0);  // nearest: 1
  EXPECT_EQ(k3->Predict(Point(2.9)), 0);  // 1, 0, 5: two votes for 0
  EXPECT_EQ(k5->Predict(Point(2.9)), 1);  // everyone: three votes for 1
  EXPECT_EQ(k3->Predict(Point(4.0)), 1);  // 5, 6, 1
  EXPECT_EQ(k1->Predict(Column({-3, 3.2, 100})), (std::vector<int>{0, 1, 1}));
  const Eigen::MatrixXd queries = Column({-3, 3.2, 100});
  EXPECT_EQ(k1->Predict(queries.row(1)), 1);  // an expression, one row
  EXPECT_EQ(k1->Predict(queries.topRows(2)), (std::vector<int>{0, 1}));
}

TEST(Knn, VoteTieGoesToNearerNeighbourThenSmallerLabel) {
  absl::StatusOr<KnnClassifier> knn =
      KnnClassifier::Fit(Column({0, 2}), {1, 0}, 2);
  ASSERT_TRUE(knn.ok());
  EXPECT_EQ(knn->Predict(Point(0.5)), 1);  // one vote each; label 1 nearer
  EXPECT_EQ(knn->Predict(Point(1.9)), 0);  // label 0 nearer
  EXPECT_EQ(knn->Predict(Point(1.0)), 0);  // equally near: smaller label
}

TEST(Knn, DistanceTieGoesToSmallerLabel) {
  absl::StatusOr<KnnClassifier> knn =
      KnnClassifier::Fit(Column({-1, 1}), {3, 2}, 1);
  ASSERT_TRUE(knn.ok());
  EXPECT_EQ(knn->Predict(Point(0.0)), 2);
  absl::StatusOr<KnnClassifier> swapped =
      KnnClassifier::Fit(Column({1, -1}), {2, 3}, 1);
  ASSERT_TRUE(swapped.ok());
  EXPECT_EQ(swapped->Predict(Point(0.0)), 2);  // not the order of the rows
}

TEST(Knn, SeparableClassesAreAllRecognized) {
  Eigen::MatrixXd x;
  std::vector<int> y;
  Blobs(30, 5, 3.0, 42, &x, &y);
  for (int k : {1, 3, 7}) {
    absl::StatusOr<double> acc = CrossValidatedAccuracy(x, y, 10, k, 1);
    ASSERT_TRUE(acc.ok()) << acc.status();
    EXPECT_DOUBLE_EQ(*acc, 1.0) << "k = " << k;
  }
}

TEST(Knn, StandardizationRescuesFeatureDrownedByScale) {
  // Feature 0 separates the classes; feature 1 is noise 1000x larger.
  std::mt19937 rng(5);
  Eigen::MatrixXd x(80, 2);
  std::vector<int> y;
  for (int i = 0; i < 80; ++i) {
    y.push_back(i % 2);
    x(i, 0) = (i % 2) * 2.0 + 0.5 * Uniform(&rng);
    x(i, 1) = 1000.0 * Uniform(&rng);
  }
  absl::StatusOr<double> raw = CrossValidatedAccuracy(x, y, 10, 1, 1);
  absl::StatusOr<double> zscored =
      CrossValidatedAccuracy(x, y, 10, 1, 1, {.standardize = true});
  ASSERT_TRUE(raw.ok() && zscored.ok());
  EXPECT_LT(*raw, 0.8);
  EXPECT_GT(*zscored, 0.95);
}

TEST(Knn, FoldsAreStratifiedAndBalanced) {
  std::vector<int> labels;
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 12 + 4 * c; ++i) labels.push_back(c);  // 12, 16, 20
  }
  absl::StatusOr<std::vector<int>> folds = StratifiedFolds(labels, 10, 9);
  ASSERT_TRUE(folds.ok()) << folds.status();
  std::vector<std::set<int>> classes(10);
  std::vector<int> sizes(10, 0);
  for (size_t i = 0; i < labels.size(); ++i) {
    const int f = (*folds)[i];
    ASSERT_GE(f, 0);
    ASSERT_LT(f, 10);
    classes[f].insert(labels[i]);
    ++sizes[f];
  }
  for (int f = 0; f < 10; ++f) {
    EXPECT_EQ(classes[f].size(), 3u) << "fold " << f;
    EXPECT_GE(sizes[f], 4);
    EXPECT_LE(sizes[f], 5);
  }
}

TEST(Knn, CrossValidationIsDeterministicPerSeed) {
  Eigen::MatrixXd x;
  std::vector<int> y;
  Blobs(25, 3, 0.4, 8, &x, &y);  // overlapping: predictions depend on folds
  auto p1 = CrossValidatedPredictions(x, y, 5, 3, 17);
  auto p2 = CrossValidatedPredictions(x, y, 5, 3, 17);
  ASSERT_TRUE(p1.ok() && p2.ok());
  EXPECT_EQ(*p1, *p2);
  auto f1 = StratifiedFolds(y, 5, 17);
  auto f2 = StratifiedFolds(y, 5, 17);
  auto f3 = StratifiedFolds(y, 5, 18);
  ASSERT_TRUE(f1.ok() && f2.ok() && f3.ok());
  EXPECT_EQ(*f1, *f2);
  EXPECT_NE(*f1, *f3);
  // Pinned so a change of generator or dealing order is noticed: splitmix64
  // is specified bit for bit, so these folds are the same on every platform.
  auto pinned = StratifiedFolds({0, 0, 0, 0, 1, 1, 1, 1}, 4, 1);
  ASSERT_TRUE(pinned.ok());
  EXPECT_EQ(*pinned, (std::vector<int>{1, 3, 0, 2, 2, 0, 1, 3}));
}

TEST(Knn, RejectsBadInput) {
  const Eigen::MatrixXd x = Column({0, 1, 2});
  absl::StatusOr<KnnClassifier> too_big = KnnClassifier::Fit(x, {0, 1, 0}, 4);
  ASSERT_FALSE(too_big.ok());
  EXPECT_THAT(too_big.status().message(), HasSubstr("k = 4"));
  EXPECT_FALSE(KnnClassifier::Fit(x, {0, 1, 0}, 0).ok());
  absl::StatusOr<KnnClassifier> mismatch = KnnClassifier::Fit(x, {0, 1}, 1);
  ASSERT_FALSE(mismatch.ok());
  EXPECT_THAT(mismatch.status().message(), HasSubstr("2 labels for 3"));
  EXPECT_FALSE(KnnClassifier::Fit(x, {0, -1, 0}, 1).ok());
  EXPECT_FALSE(KnnClassifier::Fit(Eigen::MatrixXd(0, 1), {}, 1).ok());
  Eigen::MatrixXd nan = x;
  nan(1, 0) = std::nan("");
  EXPECT_FALSE(KnnClassifier::Fit(nan, {0, 1, 0}, 1).ok());
  EXPECT_FALSE(CrossValidatedAccuracy(x, {0, 1, 0}, 4).ok());  // folds > n
  EXPECT_FALSE(CrossValidatedAccuracy(x, {0, 1, 0}, 1).ok());  // folds < 2
  EXPECT_FALSE(CrossValidatedAccuracy(x, {0, 1}, 2).ok());
  // A training fold (2 samples) smaller than k = 3.
  EXPECT_FALSE(CrossValidatedAccuracy(x, {0, 1, 0}, 3, 3).ok());
}

TEST(Knn, PredictOfWrongSizeIsInvalidLabel) {
  absl::StatusOr<KnnClassifier> knn = KnnClassifier::Fit(Column({0, 1}), {0, 1}, 1);
  ASSERT_TRUE(knn.ok());
  EXPECT_EQ(knn->Predict(Eigen::RowVectorXd::Zero(2)), kInvalidLabel);
  EXPECT_EQ(knn->Predict(Eigen::MatrixXd::Zero(3, 2)),
            (std::vector<int>(3, kInvalidLabel)));
}

}  // namespace
}  // namespace toonstyle::eval
