// Tests of the line-1 step rule (step_search.h) on scripted objectives, where
// every xi it tries is known: halving, capped growth and its relaxation,
// plain Hoyer with the cap off, the reset after a total failure, the
// Lipschitz rule and the initial step.
#include "core/factorization/step_search.h"

#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace toonstyle::nnsf::internal {
namespace {

// Steps are compared with ==: the rule only halves and multiplies by the
// options, in an order the tests repeat.

double Unused() {
  ADD_FAILURE() << "lipschitz() called although the rule does not need it";
  return 1.0;
}

// C(U') for step xi: a decrease up to `limit`, an increase above it.
// FunctionRef calls it through a const reference, hence the mutable log.
struct Scripted {
  double limit;
  mutable std::vector<double> tried;
  double operator()(double xi) const {
    tried.push_back(xi);
    return xi <= limit ? 0.0 : 2.0;
  }
};

TEST(StepSearch, HalvesUntilCDecreasesAndDoesNotGrowAfterARejection) {
  NnsfOptions o;
  o.initial_step = 1.0;
  StepSearch s(o, Unused);
  Scripted c{0.3, {}};
  const StepOutcome r = s.Search(1.0, Unused, c);
  EXPECT_EQ(c.tried, (std::vector<double>{1.0, 0.5, 0.25}));
  EXPECT_EQ(r.step, 0.25);
  EXPECT_EQ(r.passes, 3);
  EXPECT_TRUE(r.accepted());
  EXPECT_EQ(s.step(), 0.25);  // growth is for first-try accepts only
}

TEST(StepSearch, GrowthIsCappedBelowTheLastRejectedStepAndTheCapRelaxes) {
  NnsfOptions o;
  o.initial_step = 1.0;
  StepSearch s(o, Unused);
  Scripted fails_above_03{0.3, {}};
  s.Search(1.0, Unused, fails_above_03);  // rejects 1, 0.5; accepts 0.25
  Scripted always{1e9, {}};
  // First-try accepts: 0.25 -> 0.3 (x1.2, below the cap) -> the cap,
  // 0.8 * 0.5 * 1.01^n, which rises 1% per accept and is never passed.
  EXPECT_EQ(s.Search(1.0, Unused, always).passes, 1);
  EXPECT_EQ(s.step(), 0.25 * o.step_growth);
  double cap = 0.5 * o.step_cap_relax;
  for (int n = 2; n <= 30; ++n) {
    ASSERT_EQ(s.Search(1.0, Unused, always).passes, 1);
    cap *= o.step_cap_relax;
    ASSERT_LE(s.step(), o.step_cap_fraction * cap) << "accept " << n;
  }
  EXPECT_EQ(s.step(), o.step_cap_fraction * cap);  // reached, and following the cap
  EXPECT_GT(s.step(), o.step_cap_fraction * 0.5);
}

TEST(StepSearch, WithoutCapGrowthIsPlainHoyer) {
  NnsfOptions o;
  o.initial_step = 1.0;
  o.step_cap_fraction = 0;
  StepSearch s(o, Unused);
  Scripted fails_above_03{0.3, {}};
  s.Search(1.0, Unused, fails_above_03);
  Scripted always{1e9, {}};
  double want = 0.25;
  for (int n = 0; n < 10; ++n) {
    s.Search(1.0, Unused, always);
    want *= o.step_growth;
  }
  EXPECT_EQ(s.step(), want);
  EXPECT_GT(s.step(), 1.0);  // back above the step that failed
}

TEST(StepSearch, TotalFailureTriesEveryHalvingThenRestartsAtTheIterationsStep) {
  NnsfOptions o;
  o.initial_step = 0.75;
  o.max_step_halvings = 5;
  StepSearch s(o, Unused);
  Scripted never{0.0, {}};
  const StepOutcome r = s.Search(1.0, Unused, never);
  EXPECT_FALSE(r.accepted());
  EXPECT_EQ(r.step, 0.0);
  EXPECT_EQ(r.passes, 6);
  EXPECT_EQ(never.tried.back(), 0.75 / 32);
  EXPECT_EQ(s.step(), 0.75);
  // A failure sets no cap: the next first-try accepts grow freely.
  Scripted always{1e9, {}};
  s.Search(1.0, Unused, always);
  EXPECT_EQ(s.step(), 0.75 * o.step_growth);
  // A NaN objective is an increase.
  const StepOutcome n = s.Search(
      1.0, Unused, [](double) { return std::numeric_limits<double>::quiet_NaN(); });
  EXPECT_FALSE(n.accepted());
  EXPECT_EQ(s.step(), 0.75 * o.step_growth);
}

TEST(StepSearch, LipschitzRuleStartsEveryIterationAtOneOverTheNorm) {
  NnsfOptions o;
  o.step_rule = StepRule::kLipschitz;
  int calls = 0;
  double inverse_norm = 0.5;
  auto lipschitz = [&] {
    ++calls;
    return inverse_norm;
  };
  StepSearch s(o, lipschitz);  // initial_step = 0: the first step is lipschitz() too
  EXPECT_EQ(calls, 1);
  Scripted c{0.2, {}};
  EXPECT_EQ(s.Search(1.0, lipschitz, c).step, 0.125);
  inverse_norm = 0.3;  // V changed
  c.tried.clear();
  EXPECT_EQ(s.Search(1.0, lipschitz, c).step, 0.15);
  EXPECT_EQ(c.tried.front(), 0.3);
  EXPECT_EQ(calls, 3);
}

TEST(StepSearch, AcceptsAnEqualObjective) {
  NnsfOptions o;
  o.initial_step = 1.0;
  StepSearch s(o, Unused);
  EXPECT_EQ(s.Search(2.0, Unused, [](double) { return 2.0; }).passes, 1);
}

}  // namespace
}  // namespace toonstyle::nnsf::internal
