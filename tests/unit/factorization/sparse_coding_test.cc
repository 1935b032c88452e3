// Tests of Algorithm 1 (sparse_coding.h): monotone objective, constraints,
// reproducibility, thread independence, recovery, sparsity, encoding,
// cancellation and input validation.
#include "core/factorization/sparse_coding.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/factorization/row_pass.h"
#include "tests/unit/factorization/test_problems.h"

namespace toonstyle::nnsf {
namespace {

using ::testing::HasSubstr;
using testing::MakePlanted;
using testing::Uniform;

constexpr double kUnitNormTol = 1e-12;
// The objective is evaluated by the trace identity; allow rounding of that
// size when comparing with a direct evaluation.
constexpr double kIdentityRelTol = 1e-9;

void ExpectValidFactors(const Factors& f) {
  ASSERT_TRUE(f.U.allFinite());
  ASSERT_TRUE(f.V.allFinite());
  EXPECT_GE(f.U.minCoeff(), 0.0);
  EXPECT_GE(f.V.minCoeff(), 0.0);
  for (Eigen::Index i = 0; i < f.U.rows(); ++i)
    ASSERT_NEAR(f.U.row(i).norm(), 1.0, kUnitNormTol) << "row " << i;
}

void ExpectMonotone(const Summary& s) {
  double prev = s.initial_objective;
  for (const IterationRecord& r : s.history) {
    ASSERT_LE(r.objective, prev) << "iteration " << r.iteration;
    prev = r.objective;
  }
}

TEST(SparseCode, ObjectiveNeverIncreasesOverRandomProblemsBothRules) {
  for (StepRule rule : {StepRule::kAdaptive, StepRule::kLipschitz}) {
    for (int trial = 0; trial < 50; ++trial) {
      std::mt19937_64 rng(1000 + trial);
      const int n = 20 + trial % 30, d = 5 + trial % 11;
      const Eigen::MatrixXd x = Uniform(n, d, &rng, 0, 3);
      NnsfOptions o;
      o.rank = 1 + trial % (2 * d);
      o.alpha = 0.05 * (trial % 4);
      o.step_rule = rule;
      o.max_iter = 60;
      o.seed = trial;
      o.init = trial % 3 == 0 ? InitMethod::kNndsvd : InitMethod::kRandom;
      Factors f;
      absl::StatusOr<Summary> s = SparseCode(x, o, &f);
      ASSERT_TRUE(s.ok()) << s.status();
      ASSERT_NE(s->termination, TerminationType::kFailed) << s->message;
      ASSERT_FALSE(s->history.empty());
      ExpectMonotone(*s);
      ExpectValidFactors(f);
      EXPECT_LT(s->final_objective, s->initial_objective) << "trial " << trial;
      // The recorded objective (trace identity) matches a direct evaluation.
      const double direct = ReconstructionTerm(x, f.U, f.V) + o.alpha * f.V.sum();
      EXPECT_NEAR(s->final_objective, direct, kIdentityRelTol * x.squaredNorm());
    }
  }
}

TEST(SparseCode, SameSeedBitIdenticalOtherSeedDifferent) {
  std::mt19937_64 rng(3);
  const Eigen::MatrixXd x = Uniform(200, 12, &rng, 0, 3);
  NnsfOptions o;
  o.rank = 5;
  o.max_iter = 40;
  Factors a, b, c;
  ASSERT_TRUE(SparseCode(x, o, &a).ok());
  ASSERT_TRUE(SparseCode(x, o, &b).ok());
  o.seed = 43;
  ASSERT_TRUE(SparseCode(x, o, &c).ok());
  EXPECT_TRUE((a.U.array() == b.U.array()).all());
  EXPECT_TRUE((a.V.array() == b.V.array()).all());
  EXPECT_GT((a.V - c.V).norm(), 1e-6);
}

TEST(SparseCode, TwoAndThreeThreadsBitIdenticalToOneThread) {
  std::mt19937_64 rng(5);
  // More rows than one chunk (2048) so the threads really split the work; an
  // odd count so the blocked kernels run their zero-padded last block too.
  const Eigen::MatrixXd x = Uniform(9001, 34, &rng, 0, 3);
  NnsfOptions o;
  o.rank = 16;
  o.max_iter = 15;
  Factors one;
  absl::StatusOr<Summary> s1 = SparseCode(x, o, &one);
  ASSERT_TRUE(s1.ok());
  for (int threads : {2, 3}) {
    o.num_threads = threads;
    Factors many;
    absl::StatusOr<Summary> s = SparseCode(x, o, &many);
    ASSERT_TRUE(s.ok());
    EXPECT_TRUE((one.U.array() == many.U.array()).all()) << threads << " threads";
    EXPECT_TRUE((one.V.array() == many.V.array()).all()) << threads << " threads";
    EXPECT_EQ(s1->final_objective, s->final_objective) << threads << " threads";
    ExpectValidFactors(many);
  }
}

TEST(SparseCode, GenericKernelAgreesWithSelectedKernel) {
  std::mt19937_64 rng(6);
  // 3003 rows: the last block of the blocked kernels is partly padding.
  const Eigen::MatrixXd x = Uniform(3003, 34, &rng, 0, 3);
  for (int k : {7, 8, 16, 32}) {
    NnsfOptions o;
    o.rank = k;
    o.max_iter = 10;
    o.step_rule = StepRule::kLipschitz;  // no accept/reject branching on rounding
    Factors selected, generic;
    ASSERT_TRUE(SparseCode(x, o, &selected).ok());
    internal::ForceGenericKernelForTesting(true);
    const bool ok = SparseCode(x, o, &generic).ok();
    internal::ForceGenericKernelForTesting(false);
    ASSERT_TRUE(ok);
    EXPECT_LE((selected.U - generic.U).cwiseAbs().maxCoeff(), 1e-8) << "k = " << k;
    EXPECT_LE((selected.V - generic.V).cwiseAbs().maxCoeff(), 1e-8) << "k = " << k;
  }
}

// One pass of every kernel this CPU can run (blocked AVX-512, AVX2, and the
// selected one) against the generic one, on a chunk plus a 5-row tail, in
// both modes (step, and evaluate only).
TEST(RowPass, EveryKernelMatchesGenericOnOnePass) {
  std::mt19937_64 rng(8);
  const int n = 2053, d = 34;
  const Eigen::MatrixXd xc = Uniform(n, d, &rng, 0, 3);
  const PackedMatrix::RowMajor x = xc;
  for (int k : {5, 8, 16, 32}) {
    const Eigen::MatrixXd vc = Uniform(k, d, &rng);
    const PackedMatrix::RowMajor vt = vc.transpose();
    const Eigen::MatrixXd m = vc * vc.transpose();
    PackedMatrix::RowMajor u = Uniform(n, k, &rng);
    u.rowwise().normalize();
    for (double xi : {-1.0, 0.3 / m.norm()}) {
      internal::RowPassArgs args;
      args.x = x.data();
      args.u = u.data();
      args.vt = vt.data();
      args.m = m.data();
      args.n = n;
      args.d = d;
      args.k = k;
      args.xi = xi;
      PackedMatrix::RowMajor out_gen = u;
      internal::RowPassResult gen;
      internal::ForceGenericKernelForTesting(true);
      args.u_out = out_gen.data();
      internal::RunRowPass(args, 1, &gen);
      internal::ForceGenericKernelForTesting(false);
      for (const char* name : {"", "avx2+fma", "avx512f"}) {
        if (!internal::ForceKernelForTesting(name)) continue;  // not on this CPU
        PackedMatrix::RowMajor out_sel = u;
        internal::RowPassResult sel;
        args.u_out = out_sel.data();
        internal::RunRowPass(args, 2, &sel);
        ASSERT_TRUE(internal::ForceKernelForTesting(""));
        SCOPED_TRACE(std::string("kernel ") + (*name ? name : "selected"));
        ASSERT_EQ(sel.a.size(), gen.a.size());
        for (size_t i = 0; i < sel.a.size(); ++i)
          ASSERT_NEAR(sel.a[i], gen.a[i], 1e-9 * std::abs(gen.a[i]) + 1e-9) << "k " << k << " A " << i;
        for (size_t i = 0; i < sel.b.size(); ++i)
          ASSERT_NEAR(sel.b[i], gen.b[i], 1e-9 * std::abs(gen.b[i]) + 1e-9) << "k " << k << " B " << i;
        EXPECT_LE((out_sel - out_gen).cwiseAbs().maxCoeff(), 1e-12) << "k " << k << " xi " << xi;
        if (xi > 0) {
          EXPECT_GT((out_sel - u).cwiseAbs().maxCoeff(), 1e-6) << "the step moved no code";
        }
      }
    }
  }
}

// The capped growth of the adaptive rule exists to save the extra passes of
// rejected steps; it must do so without giving up monotonicity or progress.
TEST(SparseCode, CappedStepGrowthRejectsFewerStepsThanPlainHoyer) {
  std::mt19937_64 rng(9);
  const auto p = MakePlanted(4000, 16, 34, 12);
  const Eigen::MatrixXd x = p.X + Uniform(4000, 34, &rng, 0, 0.1);
  auto run = [&](double cap, int* passes) {
    NnsfOptions o;
    o.rank = 16;
    o.max_iter = 80;
    o.tol = 0;
    o.step_cap_fraction = cap;
    Factors f;
    absl::StatusOr<Summary> s = SparseCode(x, o, &f);
    EXPECT_TRUE(s.ok());
    ExpectMonotone(*s);
    *passes = 0;
    for (const IterationRecord& r : s->history) {
      EXPECT_GE(r.passes, 1);
      *passes += r.passes;
    }
    return s->final_objective;
  };
  int capped = 0, plain = 0;
  const double c_capped = run(NnsfOptions().step_cap_fraction, &capped);
  const double c_plain = run(0, &plain);
  EXPECT_GT(plain, 80) << "plain Hoyer should reject some steps here";
  EXPECT_LT(capped, plain);
  EXPECT_LT(c_capped, 1.05 * c_plain) << "the cap must not slow the descent much";
}

TEST(SparseCode, RecoversPlantedLowRankMatrix) {
  const auto p = MakePlanted(300, 4, 12, 11);
  NnsfOptions o;
  o.rank = 4;
  o.alpha = 0;
  o.max_iter = 3000;
  o.tol = 1e-12;
  o.init = InitMethod::kNndsvd;
  Factors f;
  absl::StatusOr<Summary> s = SparseCode(p.X, o, &f);
  ASSERT_TRUE(s.ok());
  ExpectMonotone(*s);
  ASSERT_GE(s->history.size(), 2u);
  EXPECT_LT(s->history.back().reconstruction, 1e-2 * s->history.front().reconstruction);
  const double rel = (p.X - f.U * f.V).norm() / p.X.norm();
  EXPECT_LT(rel, 1e-2) << s->BriefReport();
}

TEST(SparseCode, LargerAlphaGivesSparserV) {
  std::mt19937_64 rng(8);
  const auto p = MakePlanted(400, 6, 20, 8);
  NnsfOptions o;
  o.rank = 8;
  o.max_iter = 300;
  double prev_mean = std::numeric_limits<double>::infinity();
  for (double alpha : {0.0, 1.0, 10.0}) {
    o.alpha = alpha;
    Factors f;
    ASSERT_TRUE(SparseCode(p.X, o, &f).ok());
    const double mean = f.V.mean();
    EXPECT_LT(mean, prev_mean) << "alpha " << alpha;
    prev_mean = mean;
  }
}

TEST(SparseCode, CallbackCancelsEarly) {
  std::mt19937_64 rng(9);
  const Eigen::MatrixXd x = Uniform(50, 8, &rng, 0, 3);
  NnsfOptions o;
  o.rank = 4;
  o.tol = 0;
  int calls = 0;
  Factors f;
  absl::StatusOr<Summary> s = SparseCode(x, o, &f, [&](std::string_view stage, const IterationRecord&) {
    EXPECT_EQ(stage, "sparse code");
    return ++calls < 5;
  });
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->termination, TerminationType::kCancelled);
  EXPECT_EQ(s->iterations, 5);
  EXPECT_EQ(calls, 5);
  ExpectValidFactors(f);
}

TEST(SparseCode, ConvergesBeforeMaxIterWithLooseTol) {
  std::mt19937_64 rng(10);
  const Eigen::MatrixXd x = Uniform(60, 8, &rng, 0, 3);
  NnsfOptions o;
  o.rank = 3;
  o.tol = 1e-3;
  o.max_iter = 5000;
  Factors f;
  absl::StatusOr<Summary> s = SparseCode(x, o, &f);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->termination, TerminationType::kConverged) << s->BriefReport();
  EXPECT_LT(s->iterations, 5000);
}

TEST(EncodeFixedV, ReachesNearZeroErrorOnRowsFromThatV) {
  std::mt19937_64 rng(12);
  const Eigen::MatrixXd v = Uniform(5, 16, &rng);
  const Eigen::MatrixXd u0 = testing::SparseUnitRows(120, 5, &rng);
  const Eigen::MatrixXd x = u0 * v;
  NnsfOptions o;
  o.encode_iter = 2000;
  o.tol = 1e-14;
  Eigen::MatrixXd u;
  absl::StatusOr<Summary> s = EncodeFixedV(x, v, o, &u);
  ASSERT_TRUE(s.ok()) << s.status();
  ExpectMonotone(*s);
  ExpectValidFactors({u, v});
  // Lines 1-3 are projected gradient on the sphere within the orthant: a
  // row can stop at a vertex e_j (a KKT point) that is not its code, so
  // require near-zero error on almost every row rather than on all.
  int near_zero = 0;
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    near_zero += (x.row(i) - u.row(i) * v).norm() < 1e-6 * x.row(i).norm();
  EXPECT_GE(near_zero, 0.95 * x.rows()) << s->BriefReport();
  EXPECT_LT(s->final_objective, 0.02 * s->initial_objective);
}

TEST(SparseCode, HandlesZeroMatrixAndSingleRow) {
  NnsfOptions o;
  o.rank = 3;
  o.max_iter = 50;
  for (const Eigen::MatrixXd& x : {Eigen::MatrixXd(Eigen::MatrixXd::Zero(7, 5)),
                                   Eigen::MatrixXd(Eigen::MatrixXd::Constant(1, 5, 2.0))}) {
    Factors f;
    absl::StatusOr<Summary> s = SparseCode(x, o, &f);
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_NE(s->termination, TerminationType::kFailed) << s->message;
    ExpectMonotone(*s);
    ExpectValidFactors(f);
  }
}

TEST(SparseCode, RejectsInvalidInputsWithMessages) {
  std::mt19937_64 rng(13);
  Eigen::MatrixXd x = Uniform(10, 6, &rng);
  NnsfOptions o;
  o.rank = 3;
  Factors f;
  Eigen::MatrixXd bad = x;
  bad(4, 2) = std::nan("");
  auto s = SparseCode(bad, o, &f);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("row 4, column 2"));
  bad = x;
  bad(7, 1) = -0.5;
  s = SparseCode(bad, o, &f);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("negative"));
  EXPECT_THAT(s.status().message(), HasSubstr("row 7, column 1"));
  bad(7, 1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(SparseCode(bad, o, &f).ok());
  EXPECT_FALSE(SparseCode(Eigen::MatrixXd(0, 6), o, &f).ok());

  Factors wrong{Eigen::MatrixXd::Ones(10, 2), Eigen::MatrixXd::Ones(3, 6)};
  s = SparseCode(x, o, &wrong);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("initial U"));
  wrong = {Eigen::MatrixXd::Ones(10, 3), Eigen::MatrixXd::Ones(3, 5)};
  EXPECT_THAT(SparseCode(x, o, &wrong).status().message(), HasSubstr("initial V"));

  NnsfOptions bad_o = o;
  bad_o.mode = "bogus";  // "coupled" etc. are valid modes now (nnsf_options.h kModes)
  EXPECT_THAT(SparseCode(x, bad_o, &f).status().message(), HasSubstr("mode"));
  bad_o = o;
  bad_o.rank = 0;
  EXPECT_THAT(SparseCode(x, bad_o, &f).status().message(), HasSubstr("rank"));
  bad_o.rank = 25;  // > 4 d
  EXPECT_THAT(SparseCode(x, bad_o, &f).status().message(), HasSubstr("rank"));
  bad_o = o;
  bad_o.alpha = -1;
  EXPECT_THAT(SparseCode(x, bad_o, &f).status().message(), HasSubstr("alpha"));
  bad_o = o;
  bad_o.num_threads = 0;
  EXPECT_THAT(SparseCode(x, bad_o, &f).status().message(), HasSubstr("num_threads"));
  bad_o = o;
  bad_o.step_cap_fraction = 1;
  EXPECT_THAT(SparseCode(x, bad_o, &f).status().message(), HasSubstr("step_cap_fraction"));
  bad_o = o;
  bad_o.step_cap_relax = 0.5;
  EXPECT_THAT(SparseCode(x, bad_o, &f).status().message(), HasSubstr("step_cap_relax"));
  std::string error;
  EXPECT_TRUE(o.IsValid(&error));

  Eigen::MatrixXd u;
  EXPECT_THAT(EncodeFixedV(x, Eigen::MatrixXd::Ones(3, 5), o, &u).status().message(),
              HasSubstr("V is 3 by 5"));
  EXPECT_FALSE(EncodeFixedV(x, -Eigen::MatrixXd::Ones(3, 6), o, &u).ok());
}

}  // namespace
}  // namespace toonstyle::nnsf
