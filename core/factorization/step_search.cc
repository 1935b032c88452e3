// The step rule of step_search.h.
#include "core/factorization/step_search.h"

#include <algorithm>

namespace toonstyle::nnsf::internal {

StepSearch::StepSearch(const NnsfOptions& options, absl::FunctionRef<double()> lipschitz)
    : rule_(options.step_rule),
      growth_(options.step_growth),
      cap_fraction_(options.step_cap_fraction),
      cap_relax_(options.step_cap_relax),
      max_halvings_(options.max_step_halvings),
      xi_(options.initial_step > 0 ? options.initial_step : lipschitz()) {}

StepOutcome StepSearch::Search(double current, absl::FunctionRef<double()> lipschitz,
                               absl::FunctionRef<double(double xi)> trial) {
  if (rule_ == StepRule::kLipschitz) xi_ = lipschitz();
  const double start = xi_;
  StepOutcome out;
  double rejected = 0;  // the smallest step tried that raised C
  int halvings = 0;
  // Hoyer: halve until C(U') <= C(U). The row normalization of line 3 can
  // raise C even below the Lipschitz step, so both rules need the retry.
  for (; halvings <= max_halvings_; ++halvings) {
    ++out.passes;
    if (trial(xi_) <= current) {
      out.step = xi_;
      break;
    }
    rejected = xi_;
    xi_ *= 0.5;
  }
  if (!out.accepted()) {
    // No step helped; line 4 may still move V, so start there again rather
    // than at 2^-(max_step_halvings + 1) of it.
    xi_ = start;
    return out;
  }
  if (rejected > 0) xi_rejected_ = rejected;  // the cap's reference, kept across iterations
  if (halvings == 0) {
    // Accepted at the first try: grow (Hoyer)...
    double next = xi_ * growth_;
    // ...but not back up to a step that just failed: every rejection costs a
    // whole extra trial (a pass over X); on the bench data plain Hoyer was
    // rejected every ~4th iteration. The cap creeps up by cap_relax_ per
    // first-try accept, so xi is not held down for good as V changes.
    if (xi_rejected_ > 0 && cap_fraction_ > 0) {
      xi_rejected_ *= cap_relax_;
      next = std::min(next, std::max(xi_, cap_fraction_ * xi_rejected_));
    }
    xi_ = next;
  }
  return out;
}

}  // namespace toonstyle::nnsf::internal
