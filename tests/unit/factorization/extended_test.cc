// Tests of the extended Algorithm 1 (extended.h): the plain loop on a
// planted low-rank problem, the objective against a direct computation, the
// proximity and class terms, input validation and reproducibility, the
// capped step growth; the aligned (coupled dictionaries) loop; and TrainNnsf in the modes beyond the
// paper (nnsf.h), with the options that belong to them (nnsf_options.h).
#include "core/factorization/extended.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/factorization/nnsf.h"
#include "tests/unit/factorization/test_problems.h"

namespace toonstyle::nnsf {
namespace {

using ::testing::HasSubstr;
using testing::Uniform;

// Relative slack for "never increases" (the loop compares totals computed by
// the trace identity, which round differently from one iteration to the next).
constexpr double kMonotoneSlack = 1e-12;

bool NonIncreasing(double prev, double next) {
  return next <= prev + kMonotoneSlack * std::max(1.0, std::abs(prev));
}

// The extended objective of extended.h, entry by entry (no matrix identities).
ExtendedObjective DirectObjective(const Eigen::MatrixXd& X, const ExtendedTerms& t, double alpha,
                                  const Eigen::MatrixXd& U, const Eigen::MatrixXd& V,
                                  const ClassFactors* cf) {
  ExtendedObjective out;
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    for (Eigen::Index j = 0; j < X.cols(); ++j) {
      double uv = 0;
      for (Eigen::Index l = 0; l < U.cols(); ++l) uv += U(i, l) * V(l, j);
      out.reconstruction += 0.5 * (X(i, j) - uv) * (X(i, j) - uv);
    }
  }
  for (Eigen::Index i = 0; i < V.size(); ++i) out.sparsity += alpha * V.data()[i];
  if (t.v_prior != nullptr) {
    for (Eigen::Index i = 0; i < V.size(); ++i) {
      const double e = V.data()[i] - t.v_prior->data()[i];
      out.proximity += 0.5 * t.gamma * e * e;
    }
  }
  if (t.labels != nullptr && cf != nullptr) {
    const Eigen::MatrixXd pw = cf->P * cf->W.transpose();  // k by r
    for (Eigen::Index i = 0; i < U.rows(); ++i) {
      for (int c = 0; c < t.num_classes; ++c) {
        double s = 0;
        for (Eigen::Index l = 0; l < U.cols(); ++l) s += U(i, l) * pw(l, c);
        const double y = (*t.labels)(i) == c ? 1.0 : 0.0;
        out.class_term += t.beta * (s - y) * (s - y);
      }
    }
  }
  return out;
}

// P and W solved from U the way the loop does (Eq. 6, then Eq. 8).
ClassFactors FreshClassFactors(const Eigen::MatrixXd& U, const Eigen::VectorXi& labels, int r,
                               const NnsfOptions& o) {
  ClassFactors cf;
  cf.P = ClassProjector(U, r, o.psi);
  cf.W = SolveW(U * cf.P, OneHot(labels, r), o.ridge);
  return cf;
}

Eigen::VectorXi AlternatingLabels(Eigen::Index n, int r, int run) {
  Eigen::VectorXi y(n);
  for (Eigen::Index i = 0; i < n; ++i) y(i) = static_cast<int>((i / run) % r);
  return y;
}

TEST(SparseCodeExtended, WithoutTermsObjectiveNeverRisesAndPlantedLowRankIsFitted) {
  const testing::Planted p = testing::MakePlanted(60, 4, 10, 101);
  NnsfOptions o;
  o.rank = 4;
  o.alpha = 0;
  o.max_iter = 800;
  o.tol = 0;
  o.init = InitMethod::kNndsvd;
  Factors f;
  absl::StatusOr<Summary> s = SparseCodeExtended(p.X, ExtendedTerms{}, o, &f);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(f.U.rows(), 60);
  ASSERT_EQ(f.U.cols(), 4);
  ASSERT_EQ(f.V.rows(), 4);
  ASSERT_EQ(f.V.cols(), 10);
  ASSERT_FALSE(s->history.empty());
  EXPECT_EQ(s->iterations, static_cast<int>(s->history.size()));
  double prev = s->initial_objective;
  for (const IterationRecord& r : s->history) {
    EXPECT_TRUE(NonIncreasing(prev, r.objective))
        << "iteration " << r.iteration << ": " << prev << " -> " << r.objective;
    prev = r.objective;
  }
  EXPECT_GE(f.U.minCoeff(), 0.0);
  EXPECT_GE(f.V.minCoeff(), 0.0);
  for (Eigen::Index i = 0; i < f.U.rows(); ++i) EXPECT_NEAR(f.U.row(i).norm(), 1.0, 1e-12);
  const double rel = (p.X - f.U * f.V).norm() / p.X.norm();
  EXPECT_LT(rel, 0.02);
  // The reported objective is the objective of the returned factors.
  const ExtendedObjective direct = DirectObjective(p.X, ExtendedTerms{}, o.alpha, f.U, f.V, nullptr);
  EXPECT_NEAR(s->final_objective, direct.total(), 1e-8 * (1 + direct.total()));
  EXPECT_NEAR(s->history.back().reconstruction, direct.reconstruction,
              1e-8 * (1 + direct.reconstruction));
}

TEST(EvaluateExtended, EqualsDirectComputation) {
  std::mt19937_64 rng(7);
  const Eigen::MatrixXd X = Uniform(25, 7, &rng);
  const Eigen::MatrixXd U = Uniform(25, 3, &rng);
  const Eigen::MatrixXd V = Uniform(3, 7, &rng);
  const Eigen::MatrixXd prior = Uniform(3, 7, &rng);
  const Eigen::VectorXi labels = AlternatingLabels(25, 3, 4);
  ClassFactors cf;
  cf.P = Uniform(3, 3, &rng, -1, 1);
  cf.W = Uniform(3, 3, &rng, -1, 1);
  ExtendedTerms t;
  t.v_prior = &prior;
  t.gamma = 0.7;
  t.labels = &labels;
  t.num_classes = 3;
  t.beta = 2.5;
  const ExtendedObjective got = EvaluateExtended(X, t, 0.3, U, V, &cf);
  const ExtendedObjective want = DirectObjective(X, t, 0.3, U, V, &cf);
  EXPECT_NEAR(got.reconstruction, want.reconstruction, 1e-10 * want.reconstruction);
  EXPECT_NEAR(got.sparsity, want.sparsity, 1e-10 * want.sparsity);
  EXPECT_NEAR(got.proximity, want.proximity, 1e-10 * want.proximity);
  EXPECT_NEAR(got.class_term, want.class_term, 1e-10 * want.class_term);
  EXPECT_NEAR(got.total(), want.reconstruction + want.sparsity + want.proximity + want.class_term,
              1e-10 * want.total());
  EXPECT_GT(want.proximity, 0.0);
  EXPECT_GT(want.class_term, 0.0);
  // Terms that are off contribute nothing.
  const ExtendedObjective plain = EvaluateExtended(X, ExtendedTerms{}, 0.3, U, V, nullptr);
  EXPECT_EQ(plain.proximity, 0.0);
  EXPECT_EQ(plain.class_term, 0.0);
  EXPECT_NEAR(plain.reconstruction, want.reconstruction, 1e-10 * want.reconstruction);
  EXPECT_EQ(EvaluateExtended(X, t, 0.3, U, V, nullptr).class_term, 0.0);
}

TEST(SparseCodeExtended, FinalObjectiveWithBothTermsMatchesEvaluateExtended) {
  std::mt19937_64 rng(8);
  const Eigen::MatrixXd X = Uniform(40, 8, &rng);
  const Eigen::MatrixXd prior = Uniform(3, 8, &rng);
  const Eigen::VectorXi labels = AlternatingLabels(40, 2, 5);
  NnsfOptions o;
  o.rank = 3;
  o.max_iter = 35;  // ends between two refreshes
  o.tol = 0;
  ExtendedTerms t;
  t.v_prior = &prior;
  t.gamma = 0.5;
  t.labels = &labels;
  t.num_classes = 2;
  t.beta = 1.5;
  t.class_refresh = 10;
  Factors f;
  ClassFactors cf;
  absl::StatusOr<Summary> s = SparseCodeExtended(X, t, o, &f, {}, "extended", true, &cf);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(cf.P.rows(), 3);
  ASSERT_EQ(cf.P.cols(), 3);
  ASSERT_EQ(cf.W.rows(), 2);
  ASSERT_EQ(cf.W.cols(), 3);
  const ExtendedObjective e = EvaluateExtended(X, t, o.alpha, f.U, f.V, &cf);
  EXPECT_NEAR(s->final_objective, e.total(), 1e-8 * e.total());
  EXPECT_GT(e.class_term, 0.0);
  EXPECT_GT(e.proximity, 0.0);
  EXPECT_NEAR(s->history.back().reconstruction, e.reconstruction, 1e-8 * (1 + e.reconstruction));
  EXPECT_NEAR(s->history.back().sparsity, e.sparsity, 1e-12 * (1 + e.sparsity));
}

TEST(SparseCodeExtended, LargeGammaKeepsVNearThePrior) {
  std::mt19937_64 rng(9);
  const Eigen::MatrixXd X = Uniform(50, 9, &rng);
  const Eigen::MatrixXd prior = Uniform(3, 9, &rng);
  NnsfOptions o;
  o.rank = 3;
  o.max_iter = 200;
  o.tol = 0;
  // Same initialization for both runs: codes drawn here, V at the prior.
  const Eigen::MatrixXd u0 = Uniform(50, 3, &rng);
  auto run = [&](double gamma) {
    ExtendedTerms t;
    t.v_prior = &prior;
    t.gamma = gamma;
    Factors f{u0, prior};
    absl::StatusOr<Summary> s = SparseCodeExtended(X, t, o, &f);
    EXPECT_TRUE(s.ok()) << s.status();
    double prev = s.ok() ? s->initial_objective : 0;
    if (s.ok()) {
      for (const IterationRecord& r : s->history) {
        EXPECT_TRUE(NonIncreasing(prev, r.objective))
            << "gamma " << gamma << ", iteration " << r.iteration;
        prev = r.objective;
      }
    }
    return f.V;
  };
  const Eigen::MatrixXd v_free = run(0.0);
  const Eigen::MatrixXd v_prox = run(1e4);
  const double d_free = (v_free - prior).norm();
  const double d_prox = (v_prox - prior).norm();
  EXPECT_GT(d_free, 0.1 * prior.norm());  // the data pull V away without the term
  EXPECT_LT(d_prox, 0.01 * prior.norm());
  EXPECT_LT(d_prox, 0.1 * d_free);
  EXPECT_GE(v_prox.minCoeff(), 0.0);
}

TEST(SparseCodeExtended, ClassTermLowersTheClassTermAndCRisesOnlyAtRefreshes) {
  std::mt19937_64 rng(10);
  const Eigen::MatrixXd X = Uniform(80, 10, &rng);  // no class structure of its own
  const Eigen::VectorXi labels = AlternatingLabels(80, 2, 3);
  NnsfOptions o;
  o.rank = 4;
  o.max_iter = 100;  // a multiple of class_refresh: the returned P, W are fresh
  o.tol = 0;
  const Eigen::MatrixXd u0 = Uniform(80, 4, &rng);
  const Eigen::MatrixXd v0 = Uniform(4, 10, &rng);
  ExtendedTerms eval_terms;  // beta = 1: the bare ||U P W^T - Y||^2
  eval_terms.labels = &labels;
  eval_terms.num_classes = 2;
  eval_terms.beta = 1.0;

  Factors plain{u0, v0};
  ASSERT_TRUE(SparseCodeExtended(X, ExtendedTerms{}, o, &plain).ok());
  const ClassFactors plain_cf = FreshClassFactors(plain.U, labels, 2, o);
  const double plain_class = EvaluateExtended(X, eval_terms, o.alpha, plain.U, plain.V,
                                              &plain_cf).class_term;

  ExtendedTerms t = eval_terms;
  t.beta = 5.0;
  t.class_refresh = 10;
  Factors coupled{u0, v0};
  ClassFactors cf;
  absl::StatusOr<Summary> s = SparseCodeExtended(X, t, o, &coupled, {}, "coupled", true, &cf);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->iterations, 100);
  const double coupled_class =
      EvaluateExtended(X, eval_terms, o.alpha, coupled.U, coupled.V, &cf).class_term;
  EXPECT_LT(coupled_class, 0.8 * plain_class)
      << "class term with beta: " << coupled_class << ", without: " << plain_class;
  // The returned factors are those of the last refresh (iteration 100).
  const ClassFactors fresh = FreshClassFactors(coupled.U, labels, 2, o);
  EXPECT_LT((fresh.P - cf.P).norm(), 1e-9);
  EXPECT_LT((fresh.W - cf.W).norm(), 1e-9 * (1 + cf.W.norm()));

  // A refresh may raise C (Eq. 6 is not a minimizer); no other iteration may.
  double prev = s->initial_objective;
  for (const IterationRecord& r : s->history) {
    if (r.iteration % t.class_refresh != 0) {
      EXPECT_TRUE(NonIncreasing(prev, r.objective))
          << "iteration " << r.iteration << ": " << prev << " -> " << r.objective;
    }
    prev = r.objective;
  }
}

TEST(SparseCodeExtended, RejectsBadInputs) {
  std::mt19937_64 rng(11);
  const Eigen::MatrixXd X = Uniform(20, 6, &rng);
  NnsfOptions o;
  o.rank = 3;
  o.max_iter = 5;
  auto code = [&](const ExtendedTerms& t) {
    Factors f;
    return SparseCodeExtended(X, t, o, &f).status();
  };
  const Eigen::MatrixXd wrong_prior = Uniform(3, 5, &rng);
  const Eigen::MatrixXd prior = Uniform(3, 6, &rng);
  ExtendedTerms t;
  t.v_prior = &wrong_prior;
  t.gamma = 1;
  EXPECT_EQ(code(t).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(code(t).message(), HasSubstr("V_prior"));
  const Eigen::MatrixXd tall_prior = Uniform(4, 6, &rng);
  t.v_prior = &tall_prior;
  EXPECT_EQ(code(t).code(), absl::StatusCode::kInvalidArgument);
  Eigen::MatrixXd negative_prior = prior;
  negative_prior(1, 2) = -0.5;
  t.v_prior = &negative_prior;
  EXPECT_EQ(code(t).code(), absl::StatusCode::kInvalidArgument);
  t.v_prior = &prior;
  t.gamma = -1;
  EXPECT_EQ(code(t).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(code(t).message(), HasSubstr("gamma"));
  t.gamma = 1;
  EXPECT_TRUE(code(t).ok());

  Eigen::VectorXi labels = AlternatingLabels(20, 2, 2);
  ExtendedTerms c;
  c.labels = &labels;
  c.num_classes = 2;
  c.beta = 1;
  EXPECT_TRUE(code(c).ok());
  labels(4) = 2;
  EXPECT_EQ(code(c).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(code(c).message(), HasSubstr("label 2 of row 4"));
  labels(4) = -1;
  EXPECT_EQ(code(c).code(), absl::StatusCode::kInvalidArgument);
  labels(4) = 0;
  const Eigen::VectorXi short_labels = labels.head(19);
  c.labels = &short_labels;
  EXPECT_EQ(code(c).code(), absl::StatusCode::kInvalidArgument);
  c.labels = &labels;
  c.num_classes = 0;
  EXPECT_EQ(code(c).code(), absl::StatusCode::kInvalidArgument);
  c.num_classes = 2;
  c.beta = -1;
  EXPECT_EQ(code(c).code(), absl::StatusCode::kInvalidArgument);
  c.beta = 1;
  c.class_refresh = 0;
  EXPECT_EQ(code(c).code(), absl::StatusCode::kInvalidArgument);

  // Factors and data.
  Factors f;
  EXPECT_EQ(SparseCodeExtended(X, ExtendedTerms{}, o, nullptr).status().code(),
            absl::StatusCode::kInvalidArgument);
  Eigen::MatrixXd negative_x = X;
  negative_x(0, 0) = -1;
  EXPECT_EQ(SparseCodeExtended(negative_x, ExtendedTerms{}, o, &f).status().code(),
            absl::StatusCode::kInvalidArgument);
  Factors mismatched{Uniform(19, 3, &rng), Uniform(3, 6, &rng)};
  EXPECT_EQ(SparseCodeExtended(X, ExtendedTerms{}, o, &mismatched).status().code(),
            absl::StatusCode::kInvalidArgument);
  NnsfOptions bad = o;
  bad.rank = 0;
  Factors g;
  EXPECT_EQ(SparseCodeExtended(X, ExtendedTerms{}, bad, &g).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(SparseCodeExtended, SameSeedIsBitIdentical) {
  std::mt19937_64 rng(12);
  const Eigen::MatrixXd X = Uniform(30, 7, &rng);
  const Eigen::MatrixXd prior = Uniform(3, 7, &rng);
  const Eigen::VectorXi labels = AlternatingLabels(30, 2, 4);
  NnsfOptions o;
  o.rank = 3;
  o.max_iter = 40;
  o.seed = 1234;
  ExtendedTerms t;
  t.v_prior = &prior;
  t.gamma = 0.3;
  t.labels = &labels;
  t.num_classes = 2;
  t.beta = 0.7;
  t.class_refresh = 7;
  auto run = [&](uint64_t seed, Factors* f, ClassFactors* cf) {
    NnsfOptions oo = o;
    oo.seed = seed;
    absl::StatusOr<Summary> s = SparseCodeExtended(X, t, oo, f, {}, "x", true, cf);
    EXPECT_TRUE(s.ok()) << s.status();
    return s.ok() ? *s : Summary{};
  };
  Factors a, b, c;
  ClassFactors ca, cb, cc;
  const Summary sa = run(1234, &a, &ca);
  const Summary sb = run(1234, &b, &cb);
  EXPECT_TRUE(a.U == b.U);
  EXPECT_TRUE(a.V == b.V);
  EXPECT_TRUE(ca.P == cb.P);
  EXPECT_TRUE(ca.W == cb.W);
  ASSERT_EQ(sa.history.size(), sb.history.size());
  for (size_t i = 0; i < sa.history.size(); ++i)
    EXPECT_EQ(sa.history[i].objective, sb.history[i].objective) << i;
  run(99, &c, &cc);
  EXPECT_FALSE(a.V == c.V);  // the seed matters
}

TEST(SparseCodeExtended, EncodingKeepsVFixed) {
  const testing::Planted p = testing::MakePlanted(30, 3, 8, 13);
  NnsfOptions o;
  o.rank = 3;
  o.alpha = 0;
  o.encode_iter = 300;
  o.tol = 0;
  std::mt19937_64 rng(14);
  Factors f{Uniform(30, 3, &rng), p.V0};
  absl::StatusOr<Summary> s = SparseCodeExtended(p.X, ExtendedTerms{}, o, &f, {}, "encode", false);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(f.V == p.V0);
  EXPECT_EQ(s->iterations, 300);
  double prev = s->initial_objective;
  for (const IterationRecord& r : s->history) {
    EXPECT_TRUE(NonIncreasing(prev, r.objective)) << "iteration " << r.iteration;
    prev = r.objective;
  }
  // Unit-norm codes over a fixed V: each row is a small non-convex problem
  // (a sphere), so some rows stop in a local minimum; most of C goes anyway.
  EXPECT_LT(s->final_objective, 0.1 * s->initial_objective);
  EXPECT_LT((p.X - f.U * f.V).norm() / p.X.norm(), 0.15);
  Factors empty;
  EXPECT_FALSE(SparseCodeExtended(p.X, ExtendedTerms{}, o, &empty, {}, "encode", false).ok());
}

// NnsfOptions::step_cap_fraction / step_cap_relax act in these loops too (they
// share StepSearch with sparse_coding.cc; copies of the loop once ignored
// them): with the cap, fewer trial steps are rejected than with plain Hoyer,
// and the objective still never rises (except at a class refresh).
int SummedPasses(const Summary& s) {
  int passes = 0;
  for (const IterationRecord& r : s.history) passes += r.passes;
  return passes;
}

std::vector<double> AcceptedSteps(const Summary& s) {
  std::vector<double> steps;
  for (const IterationRecord& r : s.history) steps.push_back(r.step);
  return steps;
}

constexpr int kCapIterations = 80;

NnsfOptions CapOptions(double cap_fraction, double cap_relax) {
  NnsfOptions o;
  o.rank = 8;
  o.max_iter = kCapIterations;
  o.tol = 0;
  o.step_cap_fraction = cap_fraction;
  o.step_cap_relax = cap_relax;
  return o;
}

TEST(SparseCodeExtended, StepCapRejectsFewerStepsThanPlainHoyerInEveryMode) {
  const testing::Planted p = testing::MakePlanted(300, 8, 20, 3);
  std::mt19937_64 rng(103);
  const Eigen::MatrixXd x = p.X + Uniform(300, 20, &rng, 0, 0.1);
  const Eigen::MatrixXd prior = Uniform(8, 20, &rng);
  const Eigen::VectorXi labels = AlternatingLabels(300, 2, 5);
  ExtendedTerms proximal, coupled;
  proximal.v_prior = &prior;
  proximal.gamma = 0.5;
  coupled.labels = &labels;
  coupled.num_classes = 2;
  coupled.beta = 1;
  const NnsfOptions defaults;
  for (const auto& [name, t] : {std::pair<const char*, ExtendedTerms>{"plain", ExtendedTerms{}},
                                {"proximal", proximal},
                                {"coupled", coupled}}) {
    SCOPED_TRACE(name);
    auto run = [&](double cap_fraction, double cap_relax) {
      Factors f;
      absl::StatusOr<Summary> s =
          SparseCodeExtended(x, t, CapOptions(cap_fraction, cap_relax), &f);
      EXPECT_TRUE(s.ok()) << s.status();
      if (!s.ok()) return Summary{};
      EXPECT_EQ(s->iterations, kCapIterations);
      double prev = s->initial_objective;
      for (const IterationRecord& r : s->history) {
        EXPECT_GE(r.passes, 1);
        if (t.labels == nullptr || r.iteration % t.class_refresh != 0) {
          EXPECT_TRUE(NonIncreasing(prev, r.objective))
              << "iteration " << r.iteration << ": " << prev << " -> " << r.objective;
        }
        prev = r.objective;
      }
      return *s;
    };
    const Summary capped = run(defaults.step_cap_fraction, defaults.step_cap_relax);
    const Summary plain = run(0, defaults.step_cap_relax);
    // Measured: 87-88 passes capped, 96 plain (80 iterations).
    EXPECT_GT(SummedPasses(plain), kCapIterations) << "plain Hoyer should reject some steps here";
    EXPECT_LT(SummedPasses(capped), SummedPasses(plain))
        << "capped " << SummedPasses(capped) << ", plain " << SummedPasses(plain);
    EXPECT_LT(capped.final_objective, 1.1 * plain.final_objective)
        << "the cap must not slow the descent much";
    // step_cap_relax moves the cap, hence the accepted steps.
    EXPECT_NE(AcceptedSteps(run(defaults.step_cap_fraction, 1.2)), AcceptedSteps(capped));
  }
}

// Two characters whose frames are X_c = U V_c with one U on aligned rows:
// character 0 has a frame for every row (in order), character 1 for the first
// 40 rows (in a shuffled order) plus a few frames no row uses.
struct AlignedProblem {
  std::vector<Eigen::MatrixXd> X;
  Eigen::MatrixXi rows;
  Eigen::MatrixXd U0;
  std::vector<Eigen::MatrixXd> V0;
};

AlignedProblem MakeAligned(uint64_t seed) {
  constexpr int kRows = 50, kShared = 40, kExtra = 5, k = 3, d = 8;
  std::mt19937_64 rng(seed);
  AlignedProblem p;
  p.U0 = testing::SparseUnitRows(kRows, k, &rng);
  p.V0 = {Uniform(k, d, &rng), Uniform(k, d, &rng)};
  std::vector<int> perm(kShared);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  p.rows = Eigen::MatrixXi::Constant(kRows, 2, -1);
  p.X = {Eigen::MatrixXd(kRows, d), Uniform(kShared + kExtra, d, &rng)};
  for (int r = 0; r < kRows; ++r) {
    p.rows(r, 0) = r;
    p.X[0].row(r) = p.U0.row(r) * p.V0[0];
    if (r < kShared) {
      p.rows(r, 1) = perm[r];
      p.X[1].row(perm[r]) = p.U0.row(r) * p.V0[1];
    }
  }
  return p;
}

// Objective of the aligned problem over the (row, character) pairs present,
// and sum of |x|^2 over them.
std::pair<double, double> AlignedReconstruction(const AlignedProblem& p, const Eigen::MatrixXd& u,
                                                const std::vector<Eigen::MatrixXd>& v) {
  double recon = 0, norm = 0;
  for (Eigen::Index r = 0; r < p.rows.rows(); ++r) {
    for (int c = 0; c < 2; ++c) {
      if (p.rows(r, c) < 0) continue;
      const Eigen::RowVectorXd x = p.X[c].row(p.rows(r, c));
      recon += 0.5 * (x - u.row(r) * v[c]).squaredNorm();
      norm += x.squaredNorm();
    }
  }
  return {recon, norm};
}

void ExpectMonotone(const Summary& s) {
  double prev = s.initial_objective;
  for (const IterationRecord& r : s.history) {
    EXPECT_TRUE(NonIncreasing(prev, r.objective))
        << "iteration " << r.iteration << ": " << prev << " -> " << r.objective;
    prev = r.objective;
  }
}

TEST(SparseCodeAligned, FromRandomStartObjectiveDecreasesMonotonically) {
  const AlignedProblem p = MakeAligned(21);
  NnsfOptions o;
  o.rank = 3;
  o.alpha = 0;
  o.max_iter = 600;
  o.tol = 0;
  std::mt19937_64 rng(22);
  Eigen::MatrixXd u = Uniform(p.rows.rows(), 3, &rng);
  std::vector<Eigen::MatrixXd> v = {Uniform(3, 8, &rng), Uniform(3, 8, &rng)};
  absl::StatusOr<Summary> s = SparseCodeAligned(p.X, p.rows, o, &u, &v);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->iterations, 600);
  ExpectMonotone(*s);
  // A random start may end in a local minimum, but well below where it began.
  EXPECT_LT(s->final_objective, 0.05 * s->initial_objective);
  const auto [recon, norm] = AlignedReconstruction(p, u, v);
  EXPECT_NEAR(s->final_objective, recon, 1e-8 * (1 + recon));
  EXPECT_GE(u.minCoeff(), 0.0);
  for (Eigen::Index r = 0; r < u.rows(); ++r) EXPECT_NEAR(u.row(r).norm(), 1.0, 1e-12);
  for (const auto& m : v) EXPECT_GE(m.minCoeff(), 0.0);
}

TEST(SparseCodeAligned, RecoversPlantedStylesFromRoughCodes) {
  const AlignedProblem p = MakeAligned(23);
  NnsfOptions o;
  o.rank = 3;
  o.alpha = 0;
  o.max_iter = 600;
  o.tol = 0;
  std::mt19937_64 rng(24);
  // Codes: the planted ones with 30% noise; style weights: random.
  Eigen::MatrixXd u = p.U0 + 0.3 * Uniform(p.rows.rows(), 3, &rng);
  std::vector<Eigen::MatrixXd> v = {Uniform(3, 8, &rng), Uniform(3, 8, &rng)};
  absl::StatusOr<Summary> s = SparseCodeAligned(p.X, p.rows, o, &u, &v);
  ASSERT_TRUE(s.ok()) << s.status();
  ExpectMonotone(*s);
  const auto [recon, norm] = AlignedReconstruction(p, u, v);
  EXPECT_NEAR(s->final_objective, recon, 1e-8 * (1 + recon));
  EXPECT_LT(std::sqrt(2 * recon / norm), 0.01);
  // Codes are unit rows as planted, so V_c is identified: it is V0_c.
  for (int c = 0; c < 2; ++c)
    EXPECT_LT((v[c] - p.V0[c]).norm() / p.V0[c].norm(), 0.05) << "character " << c;
}

TEST(SparseCodeAligned, StepCapRejectsFewerStepsThanPlainHoyer) {
  // Two characters with the planted codes, character 1 on 3 rows in 4.
  const testing::Planted p = testing::MakePlanted(300, 8, 20, 3);
  std::mt19937_64 rng(203);
  const Eigen::MatrixXd style = Uniform(8, 20, &rng, 0.6, 1.4);
  const std::vector<Eigen::MatrixXd> x = {
      p.X + Uniform(300, 20, &rng, 0, 0.1),
      p.U0 * (p.V0.array() * style.array()).matrix() + Uniform(300, 20, &rng, 0, 0.1)};
  Eigen::MatrixXi rows(300, 2);
  for (int r = 0; r < 300; ++r) {
    rows(r, 0) = r;
    rows(r, 1) = r % 4 == 0 ? -1 : r;
  }
  const Eigen::MatrixXd u0 = Uniform(300, 8, &rng);
  const std::vector<Eigen::MatrixXd> v0 = {Uniform(8, 20, &rng), Uniform(8, 20, &rng)};
  auto run = [&](double cap_fraction, double cap_relax) {
    Eigen::MatrixXd u = u0;
    std::vector<Eigen::MatrixXd> v = v0;
    absl::StatusOr<Summary> s =
        SparseCodeAligned(x, rows, CapOptions(cap_fraction, cap_relax), &u, &v);
    EXPECT_TRUE(s.ok()) << s.status();
    if (!s.ok()) return Summary{};
    EXPECT_EQ(s->iterations, kCapIterations);
    ExpectMonotone(*s);
    return *s;
  };
  const NnsfOptions defaults;
  const Summary capped = run(defaults.step_cap_fraction, defaults.step_cap_relax);
  const Summary plain = run(0, defaults.step_cap_relax);
  // Measured: 87 passes capped, 95 plain (80 iterations).
  EXPECT_GT(SummedPasses(plain), kCapIterations) << "plain Hoyer should reject some steps here";
  EXPECT_LT(SummedPasses(capped), SummedPasses(plain))
      << "capped " << SummedPasses(capped) << ", plain " << SummedPasses(plain);
  EXPECT_LT(capped.final_objective, 1.1 * plain.final_objective)
      << "the cap must not slow the descent much";
  EXPECT_NE(AcceptedSteps(run(defaults.step_cap_fraction, 1.2)), AcceptedSteps(capped));
}

TEST(SparseCodeAligned, RejectsInconsistentShapes) {
  const AlignedProblem p = MakeAligned(25);
  NnsfOptions o;
  o.rank = 3;
  o.max_iter = 3;
  std::mt19937_64 rng(24);
  Eigen::MatrixXd u = Uniform(p.rows.rows(), 3, &rng);
  std::vector<Eigen::MatrixXd> v = {Uniform(3, 8, &rng), Uniform(3, 8, &rng)};
  Eigen::MatrixXd short_u = u.topRows(10);
  EXPECT_EQ(SparseCodeAligned(p.X, p.rows, o, &short_u, &v).status().code(),
            absl::StatusCode::kInvalidArgument);
  std::vector<Eigen::MatrixXd> one_v = {v[0]};
  EXPECT_EQ(SparseCodeAligned(p.X, p.rows, o, &u, &one_v).status().code(),
            absl::StatusCode::kInvalidArgument);
  std::vector<Eigen::MatrixXd> narrow_v = {v[0], Uniform(3, 7, &rng)};
  EXPECT_EQ(SparseCodeAligned(p.X, p.rows, o, &u, &narrow_v).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SparseCodeAligned(p.X, p.rows, o, nullptr, &v).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(SparseCodeAligned(p.X, p.rows, o, &u, &v).ok());
}

// Two characters, two classes, frames X_c = U V_c with the same codes U for
// frame i of both characters (class 0 on components {0, 1}, class 1 {2, 3}).
NnsfData MakeSharedCodeData(uint64_t seed, int n = 60) {
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(n, 4);
  Eigen::VectorXi y(n);
  for (int i = 0; i < n; ++i) {
    y(i) = (i / 10) % 2;
    u.block(i, 2 * y(i), 1, 2) = Uniform(1, 2, &rng, 0.2, 1.0);
    u.row(i).normalize();
  }
  const Eigen::MatrixXd v0 = Uniform(4, 12, &rng);
  NnsfData data;
  data.num_classes = 2;
  for (int c = 0; c < 2; ++c) {
    const Eigen::MatrixXd style = Uniform(4, 12, &rng, 0.6, 1.4);
    data.X.push_back(u * (v0.array() * style.array()).matrix());
    data.labels.push_back(y);
  }
  return data;
}

NnsfOptions SmallOptions(const std::string& mode) {
  NnsfOptions o;
  o.mode = mode;
  o.rank = 4;
  o.max_iter = 150;
  o.pooled_iter = 150;
  o.encode_iter = 150;
  o.alpha = 0.001;
  return o;
}

Eigen::MatrixXi DiagonalRows(int n) {
  Eigen::MatrixXi a(n, 2);
  for (int i = 0; i < n; ++i) a(i, 0) = a(i, 1) = i;
  return a;
}

TEST(TrainNnsfAligned, RejectsMissingOrBadAlignedRows) {
  NnsfData data = MakeSharedCodeData(41, 30);
  const NnsfOptions o = SmallOptions("aligned");
  NnsfModel model;
  auto status = [&](const Eigen::MatrixXi& a) {
    NnsfData d = data;
    d.aligned = a;
    return TrainNnsf(d, o, &model).status();
  };
  absl::Status s = status(Eigen::MatrixXi());
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("needs NnsfData.aligned"));

  Eigen::MatrixXi a = DiagonalRows(30);
  a.row(7).setConstant(-1);
  s = status(a);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("row 7 has no frame"));

  a = DiagonalRows(30);
  a.col(1).setConstant(-1);
  s = status(a);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("character 1 appears in no row"));

  a = DiagonalRows(30);
  a(3, 1) = 30;
  s = status(a);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("row 3, character 1: frame 30"));
  a(3, 1) = -2;
  s = status(a);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("frame -2"));

  s = status(Eigen::MatrixXi::Zero(5, 3));
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("columns"));

  // Paper mode ignores the rows entirely.
  NnsfData d = data;
  d.aligned = Eigen::MatrixXi();
  EXPECT_TRUE(TrainNnsf(d, SmallOptions("paper"), &model).ok());
}

TEST(TrainNnsfAligned, ModelHasPerCharacterShapesAndFits) {
  NnsfData data = MakeSharedCodeData(42);
  // Character 1 gets extra frames the rows do not use.
  std::mt19937_64 rng(43);
  Eigen::MatrixXd x1(70, 12);
  x1 << data.X[1], Uniform(10, 12, &rng);
  data.X[1] = x1;
  Eigen::VectorXi y1(70);
  y1 << data.labels[1], Eigen::VectorXi::Zero(10);
  data.labels[1] = y1;
  data.aligned = DiagonalRows(60);
  const NnsfOptions o = SmallOptions("aligned");
  NnsfModel model;
  absl::StatusOr<TrainSummary> s = TrainNnsf(data, o, &model);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(model.U.size(), 2u);
  ASSERT_EQ(model.V.size(), 2u);
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(model.U[c].rows(), data.X[c].rows());
    EXPECT_EQ(model.U[c].cols(), 4);
    EXPECT_EQ(model.V[c].rows(), 4);
    EXPECT_EQ(model.V[c].cols(), 12);
    EXPECT_GE(model.V[c].minCoeff(), 0.0);
  }
  EXPECT_EQ(model.V_pooled.rows(), 4);
  EXPECT_EQ(model.W.rows(), 2);
  EXPECT_EQ(model.W.cols(), 4);
  EXPECT_EQ(model.P.rows(), 4);
  EXPECT_GT(s->aligned.iterations, 0);
  EXPECT_LE(s->aligned.final_objective, s->aligned.initial_objective);
  ASSERT_EQ(s->per_character.size(), 2u);
  EXPECT_TRUE(std::isfinite(s->objective));
  EXPECT_TRUE(std::isfinite(s->class_term));
  // The planted frames of both characters are explained by their V_c.
  EXPECT_LT((data.X[0] - model.U[0] * model.V[0]).norm() / data.X[0].norm(), 0.1);
  EXPECT_LT((data.X[1].topRows(60) - model.U[1].topRows(60) * model.V[1]).norm() /
                data.X[1].topRows(60).norm(),
            0.1);
}

TEST(TrainNnsfModes, CoupledAndProximalHaveShapesFiniteObjectiveAndAreReproducible) {
  const NnsfData data = MakeSharedCodeData(51);
  for (const std::string mode : {"coupled", "proximal"}) {
    NnsfOptions o = SmallOptions(mode);
    o.seed = 77;
    NnsfModel a, b;
    std::vector<std::string> stages;
    absl::StatusOr<TrainSummary> sa =
        TrainNnsf(data, o, &a, [&](std::string_view stage, const IterationRecord&) {
          if (stages.empty() || stages.back() != stage) stages.emplace_back(stage);
          return true;
        });
    ASSERT_TRUE(sa.ok()) << mode << ": " << sa.status();
    EXPECT_THAT(stages,
                ::testing::ElementsAre("pooled", "character 0", "character 1", "class term"))
        << mode;
    absl::StatusOr<TrainSummary> sb = TrainNnsf(data, o, &b);
    ASSERT_TRUE(sb.ok()) << mode << ": " << sb.status();
    ASSERT_EQ(a.U.size(), 2u);
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(a.U[c].rows(), data.X[c].rows()) << mode;
      EXPECT_EQ(a.U[c].cols(), 4) << mode;
      EXPECT_EQ(a.V[c].rows(), 4) << mode;
      EXPECT_EQ(a.V[c].cols(), 12) << mode;
      EXPECT_TRUE(a.U[c] == b.U[c]) << mode << " character " << c;
      EXPECT_TRUE(a.V[c] == b.V[c]) << mode << " character " << c;
      EXPECT_LT((data.X[c] - a.U[c] * a.V[c]).norm() / data.X[c].norm(), 0.15) << mode;
    }
    EXPECT_TRUE(a.W == b.W) << mode;
    EXPECT_TRUE(std::isfinite(sa->objective)) << mode;
    EXPECT_TRUE(std::isfinite(sa->class_term)) << mode;
    EXPECT_EQ(sa->objective, sb->objective) << mode;
    EXPECT_EQ(sa->per_character.size(), 2u) << mode;
  }
}

TEST(TrainNnsfModes, ProximalWithLargeGammaStaysAtThePooledV) {
  const NnsfData data = MakeSharedCodeData(52);
  NnsfOptions paper = SmallOptions("paper");
  NnsfOptions prox = SmallOptions("proximal");
  prox.gamma = 1e4;
  NnsfModel mp, mx;
  ASSERT_TRUE(TrainNnsf(data, paper, &mp).ok());
  ASSERT_TRUE(TrainNnsf(data, prox, &mx).ok());
  EXPECT_TRUE(mp.V_pooled == mx.V_pooled);  // same pooled stage
  for (int c = 0; c < 2; ++c) {
    const double d_paper = (mp.V[c] - mp.V_pooled).norm();
    const double d_prox = (mx.V[c] - mx.V_pooled).norm();
    EXPECT_LT(d_prox, 0.1 * d_paper) << "character " << c;
  }
}

TEST(NnsfOptions, ValidatesTheFieldsOfTheNewModes) {
  std::string error;
  for (const char* mode : kModes) {
    NnsfOptions o;
    o.mode = mode;
    EXPECT_TRUE(o.IsValid(&error)) << mode << ": " << error;
  }
  NnsfOptions o;
  o.mode = "bogus";
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("unknown mode 'bogus'; known: paper, coupled, proximal, aligned"));
  EXPECT_FALSE(o.IsValid(nullptr));
  auto invalid = [&](auto mutate, const char* field) {
    NnsfOptions b;
    mutate(&b);
    std::string e;
    EXPECT_FALSE(b.IsValid(&e)) << field;
    EXPECT_THAT(e, HasSubstr(field));
  };
  invalid([](NnsfOptions* b) { b->transfer = "copy"; }, "transfer");
  invalid([](NnsfOptions* b) { b->gamma = -0.1; }, "gamma");
  invalid([](NnsfOptions* b) { b->gamma = std::nan(""); }, "gamma");
  invalid([](NnsfOptions* b) { b->class_refresh = 0; }, "class_refresh");
  invalid([](NnsfOptions* b) { b->align_stride = 0; }, "align_stride");
  invalid([](NnsfOptions* b) { b->smooth_seconds = -0.01; }, "smooth_seconds");
  invalid([](NnsfOptions* b) { b->smooth_seconds = 10.5; }, "smooth_seconds");
  NnsfOptions ok;
  ok.transfer = "residual";
  ok.timing = true;
  ok.gamma = 0;
  ok.smooth_seconds = 10;
  ok.align_stride = 1;
  ok.class_refresh = 1;
  EXPECT_TRUE(ok.IsValid(&error)) << error;
}

}  // namespace
}  // namespace toonstyle::nnsf
