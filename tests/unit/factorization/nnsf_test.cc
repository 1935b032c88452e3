// Tests of multi-character training and the class term (nnsf.h): Eq. 6
// projector, Eq. 8 solution, classification of a planted 2-class problem,
// translation and input validation.
#include "core/factorization/nnsf.h"

#include <Eigen/LU>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/unit/factorization/test_problems.h"

namespace toonstyle::nnsf {
namespace {

using ::testing::HasSubstr;
using testing::Uniform;

constexpr double kAlgebraTol = 1e-9;

TEST(ClassProjector, IsSymmetricIdempotentOfRankR) {
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::MatrixXd u = testing::SparseUnitRows(80, 6, &rng);
    const int r = 1 + trial % 5;
    const Eigen::MatrixXd p = ClassProjector(u, r, {});
    EXPECT_LT((p - p.transpose()).norm(), kAlgebraTol);
    EXPECT_LT((p * p - p).norm(), kAlgebraTol);
    EXPECT_NEAR(p.trace(), r, kAlgebraTol);
  }
}

TEST(ClassProjector, PsiWeightsTheEigenvectors) {
  std::mt19937_64 rng(22);
  const Eigen::MatrixXd u = testing::SparseUnitRows(80, 5, &rng);
  const Eigen::MatrixXd p = ClassProjector(u, 2, {2.0, 0.5});
  EXPECT_NEAR(p.trace(), 2.5, kAlgebraTol);
  EXPECT_LT((p - p.transpose()).norm(), kAlgebraTol);
}

TEST(SolveW, MatchesDirectFormulaOfEq8) {
  std::mt19937_64 rng(23);
  const Eigen::MatrixXd u = Uniform(50, 6, &rng);
  Eigen::VectorXi labels(50);
  for (int i = 0; i < 50; ++i) labels(i) = i % 3;
  const Eigen::MatrixXd y = OneHot(labels, 3);
  const double eps = 1e-3;
  const Eigen::MatrixXd direct =
      y.transpose() * u * (u.transpose() * u + eps * Eigen::MatrixXd::Identity(6, 6)).inverse();
  const Eigen::MatrixXd w = SolveW(u, y, eps);
  ASSERT_EQ(w.rows(), 3);
  ASSERT_EQ(w.cols(), 6);
  EXPECT_LT((w - direct).norm(), kAlgebraTol * (1 + direct.norm()));
}

// Two characters, two motion classes: class 0 frames use components {0, 1},
// class 1 frames {2, 3}; each character scales the shared weights.
NnsfData MakeTwoClassData(uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Eigen::MatrixXd v0 = Uniform(4, 12, &rng);
  NnsfData data;
  data.num_classes = 2;
  for (int c = 0; c < 2; ++c) {
    const int n = 120;
    Eigen::MatrixXd u = Eigen::MatrixXd::Zero(n, 4);
    Eigen::VectorXi y(n);
    for (int i = 0; i < n; ++i) {
      y(i) = (i / 10) % 2;
      const Eigen::MatrixXd w = Uniform(1, 2, &rng, 0.2, 1.0);
      u.block(i, 2 * y(i), 1, 2) = w;
      u.row(i).normalize();
    }
    const Eigen::MatrixXd style = Uniform(4, 12, &rng, 0.8, 1.2);
    data.X.push_back(u * (v0.array() * style.array()).matrix());
    data.labels.push_back(y);
  }
  return data;
}

TEST(TrainNnsf, ClassTermClassifiesPlantedTwoClassFrames) {
  const NnsfData data = MakeTwoClassData(31);
  NnsfOptions o;
  o.rank = 4;
  o.max_iter = 300;
  o.pooled_iter = 300;
  o.init = InitMethod::kNndsvd;
  NnsfModel model;
  absl::StatusOr<TrainSummary> s = TrainNnsf(data, o, &model);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(model.U.size(), 2u);
  ASSERT_EQ(model.W.rows(), 2);
  ASSERT_EQ(model.W.cols(), 4);
  ASSERT_EQ(s->per_character.size(), 2u);
  int correct = 0, total = 0;
  for (int c = 0; c < 2; ++c) {
    const Eigen::VectorXi pred = PredictClasses(model.U[c], model);
    correct += (pred.array() == data.labels[c].array()).count();
    total += static_cast<int>(pred.size());
  }
  EXPECT_GT(static_cast<double>(correct) / total, 0.9);
  EXPECT_GT(s->class_term, 0.0);
  EXPECT_NEAR(s->objective,
              s->per_character[0].final_objective + s->per_character[1].final_objective +
                  o.beta * s->class_term,
              1e-9 * s->objective);
}

TEST(TrainNnsf, CharacterFactorsStartFromPooledAndFitTheirData) {
  const NnsfData data = MakeTwoClassData(32);
  NnsfOptions o;
  o.rank = 4;
  o.alpha = 0.001;
  std::vector<std::string> stages;
  NnsfModel model;
  absl::StatusOr<TrainSummary> s =
      TrainNnsf(data, o, &model, [&](std::string_view stage, const IterationRecord&) {
        if (stages.empty() || stages.back() != stage) stages.emplace_back(stage);
        return true;
      });
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_THAT(stages, ::testing::ElementsAre("pooled", "character 0", "character 1", "class term"));
  for (int c = 0; c < 2; ++c) {
    EXPECT_GE(model.V[c].minCoeff(), 0.0);
    // Each character's own run improves on the pooled fit of its frames.
    EXPECT_LE(s->per_character[c].final_objective, s->per_character[c].initial_objective);
    const Eigen::MatrixXd x = TranslateCodes(model.U[c], model.V[c]);
    EXPECT_LT((x - data.X[c]).norm() / data.X[c].norm(), 0.05);
  }
  // Translation: character 0's codes with character 1's weights has the
  // shape of character 0's clip.
  const Eigen::MatrixXd t = TranslateCodes(model.U[0], model.V[1]);
  EXPECT_EQ(t.rows(), data.X[0].rows());
  EXPECT_EQ(t.cols(), data.X[0].cols());
}

TEST(TrainNnsf, CancelReturnsCancelledStatus) {
  const NnsfData data = MakeTwoClassData(33);
  NnsfOptions o;
  o.rank = 4;
  NnsfModel model;
  absl::StatusOr<TrainSummary> s = TrainNnsf(
      data, o, &model, [](std::string_view stage, const IterationRecord&) { return stage == "pooled"; });
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), absl::StatusCode::kCancelled);
  EXPECT_THAT(s.status().message(), HasSubstr("character 0"));
}

TEST(TrainNnsf, RejectsInvalidDataWithMessages) {
  const NnsfData good = MakeTwoClassData(34);
  NnsfOptions o;
  o.rank = 4;
  NnsfModel model;
  NnsfData d = good;
  d.labels[1](7) = 2;
  EXPECT_THAT(TrainNnsf(d, o, &model).status().message(), HasSubstr("character 1, frame 7"));
  d = good;
  d.labels[0](3) = -1;
  EXPECT_THAT(TrainNnsf(d, o, &model).status().message(), HasSubstr("frame 3"));
  d = good;
  d.X[1](5, 2) = -1;
  EXPECT_THAT(TrainNnsf(d, o, &model).status().message(), HasSubstr("X of character 1"));
  d = good;
  d.X[1] = Eigen::MatrixXd(0, 12);
  d.labels[1] = Eigen::VectorXi(0);
  EXPECT_THAT(TrainNnsf(d, o, &model).status().message(), HasSubstr("empty"));
  d = good;
  d.X[1] = Eigen::MatrixXd::Ones(120, 11);
  EXPECT_THAT(TrainNnsf(d, o, &model).status().message(), HasSubstr("columns"));
  d = good;
  d.labels.pop_back();
  EXPECT_FALSE(TrainNnsf(d, o, &model).ok());
  d = good;
  d.num_classes = 0;
  EXPECT_THAT(TrainNnsf(d, o, &model).status().message(), HasSubstr("num_classes"));
  EXPECT_FALSE(TrainNnsf(NnsfData{}, o, &model).ok());
  NnsfOptions bad = o;
  bad.psi = {1, 1, 1};
  EXPECT_THAT(TrainNnsf(good, bad, &model).status().message(), HasSubstr("psi"));
  bad = o;
  bad.mode = "bogus";
  EXPECT_THAT(TrainNnsf(good, bad, &model).status().message(),
              HasSubstr("unknown mode 'bogus'; known: paper, coupled, proximal, aligned"));
}

}  // namespace
}  // namespace toonstyle::nnsf
