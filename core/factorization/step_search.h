// The step rule of Algorithm 1 line 1 (U' = U - xi G), written once for every
// loop that runs it: RunAlgorithm1 (sparse_coding.cc, the paper's objective)
// and SparseCodeExtended / SparseCodeAligned (extended.cc, the modes beyond
// the paper). Each loop knows how to form a trial U' for a step xi and what C
// it has; StepSearch only decides which xi to try, which to accept and where
// the next iteration starts (NnsfOptions::step_rule and the step_* fields).
//
// One iteration, Search(current C, lipschitz, trial):
//   kLipschitz: xi = 1 / ||V V^T||_2 (the loop's `lipschitz`), every iteration;
//   kAdaptive:  xi = where the previous iteration left it;
//   then, both rules (Hoyer 2002): trial(xi); accept if C(U') <= C(U), else
//   halve xi and retry, at most max_step_halvings times. So the recorded C
//   never rises in lines 1-3. After an accept at the first try xi grows by
//   step_growth, capped (see below); after a total failure xi goes back to
//   the iteration's starting value (U is left unchanged, and line 4 may still
//   move V, after which the same xi may work again).
//
// Thread-safety: not thread-safe; one StepSearch per loop, used by the thread
// that runs it. The trial callable may run the row pass on a pool.
#pragma once

#include "absl/functional/function_ref.h"
#include "core/factorization/nnsf_options.h"

namespace toonstyle::nnsf::internal {

// What one iteration's search did.
struct StepOutcome {
  double step = 0;  // the accepted xi; 0 if every trial raised C (U stays)
  int passes = 0;   // trials evaluated: 1 + rejected ones (IterationRecord::passes)
  bool accepted() const { return step > 0; }
};

class StepSearch {
 public:
  // Starts at options.initial_step, or at lipschitz() (1 / ||V V^T||_2 of the
  // initial V, a scale-free start) when that is 0; lipschitz is only called
  // then. The options must be valid (NnsfOptions::IsValid); they are copied.
  StepSearch(const NnsfOptions& options, absl::FunctionRef<double()> lipschitz);

  // Lines 1-3 of one iteration, as in the header comment. `current` is C at
  // the current U; trial(xi) forms U' for step xi and returns C(U') (a NaN
  // counts as an increase). Trials are evaluated in order and the search stops
  // at the first accepted one, so after an accept the caller's last trial is
  // the accepted U'. lipschitz is called once, under kLipschitz only.
  StepOutcome Search(double current, absl::FunctionRef<double()> lipschitz,
                     absl::FunctionRef<double(double xi)> trial);

  // The xi the next Search starts from (kAdaptive).
  double step() const { return xi_; }

 private:
  StepRule rule_;
  double growth_;        // NnsfOptions::step_growth
  double cap_fraction_;  // NnsfOptions::step_cap_fraction (0 = plain Hoyer)
  double cap_relax_;     // NnsfOptions::step_cap_relax
  int max_halvings_;     // NnsfOptions::max_step_halvings
  double xi_;            // the next iteration's first step
  double xi_rejected_ = 0;  // the last step that raised C before an accept (0 = none yet)
};

}  // namespace toonstyle::nnsf::internal
