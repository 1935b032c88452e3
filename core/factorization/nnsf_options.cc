// Validation and reporting for nnsf_options.h.
#include "core/factorization/nnsf_options.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace toonstyle::nnsf {
namespace {

bool Fail(std::string* error, std::string message) {
  if (error != nullptr) *error = std::move(message);
  return false;
}

}  // namespace

bool NnsfOptions::IsValid(std::string* error) const {
  bool known = false;
  for (const char* m : kModes) known = known || mode == m;
  if (!known)
    return Fail(error, absl::StrCat("NnsfOptions.mode: unknown mode '", mode,
                                    "'; known: paper, coupled, proximal, aligned"));
  bool known_transfer = false;
  for (const char* t : kTransfers) known_transfer = known_transfer || transfer == t;
  if (!known_transfer)
    return Fail(error, absl::StrCat("NnsfOptions.transfer: unknown transfer '", transfer,
                                    "'; known: codes, residual, moments, residual_moments"));
  if (!std::isfinite(gamma) || gamma < 0)
    return Fail(error, absl::StrCat("NnsfOptions.gamma must be finite and >= 0, got ", gamma));
  if (!std::isfinite(smooth_seconds) || smooth_seconds < 0 || smooth_seconds > 10)
    return Fail(error, absl::StrCat("NnsfOptions.smooth_seconds must be in [0, 10], got ", smooth_seconds));
  if (align_stride < 1)
    return Fail(error, absl::StrCat("NnsfOptions.align_stride must be >= 1, got ", align_stride));
  if (class_refresh < 1)
    return Fail(error, absl::StrCat("NnsfOptions.class_refresh must be >= 1, got ", class_refresh));
  if (rank < 1) return Fail(error, absl::StrCat("NnsfOptions.rank must be >= 1, got ", rank));
  if (!std::isfinite(alpha) || alpha < 0)
    return Fail(error, absl::StrCat("NnsfOptions.alpha must be finite and >= 0, got ", alpha));
  if (!std::isfinite(beta) || beta < 0)
    return Fail(error, absl::StrCat("NnsfOptions.beta must be finite and >= 0, got ", beta));
  if (max_iter < 1) return Fail(error, absl::StrCat("NnsfOptions.max_iter must be >= 1, got ", max_iter));
  if (!std::isfinite(tol) || tol < 0)
    return Fail(error, absl::StrCat("NnsfOptions.tol must be finite and >= 0, got ", tol));
  if (!std::isfinite(initial_step) || initial_step < 0)
    return Fail(error, absl::StrCat("NnsfOptions.initial_step must be finite and >= 0 (0 = auto), got ",
                                    initial_step));
  if (!std::isfinite(step_growth) || step_growth < 1)
    return Fail(error, absl::StrCat("NnsfOptions.step_growth must be >= 1, got ", step_growth));
  if (!std::isfinite(step_cap_fraction) || step_cap_fraction < 0 || step_cap_fraction >= 1)
    return Fail(error, absl::StrCat("NnsfOptions.step_cap_fraction must be in [0, 1), got ",
                                    step_cap_fraction));
  if (!std::isfinite(step_cap_relax) || step_cap_relax < 1)
    return Fail(error,
                absl::StrCat("NnsfOptions.step_cap_relax must be >= 1, got ", step_cap_relax));
  if (max_step_halvings < 0)
    return Fail(error, absl::StrCat("NnsfOptions.max_step_halvings must be >= 0, got ", max_step_halvings));
  if (!std::isfinite(ridge) || ridge <= 0)
    return Fail(error, absl::StrCat("NnsfOptions.ridge (eps of Eq. 8) must be > 0, got ", ridge));
  for (size_t i = 0; i < psi.size(); ++i) {
    if (!std::isfinite(psi[i]) || psi[i] < 0)
      return Fail(error, absl::StrCat("NnsfOptions.psi[", i, "] must be finite and >= 0, got ", psi[i]));
  }
  if (pooled_iter < 1)
    return Fail(error, absl::StrCat("NnsfOptions.pooled_iter must be >= 1, got ", pooled_iter));
  if (encode_iter < 1)
    return Fail(error, absl::StrCat("NnsfOptions.encode_iter must be >= 1, got ", encode_iter));
  if (num_threads < 1 || num_threads > 256)
    return Fail(error, absl::StrCat("NnsfOptions.num_threads must be in [1, 256], got ", num_threads));
  return true;
}

std::string_view TerminationTypeName(TerminationType t) {
  switch (t) {
    case TerminationType::kConverged: return "CONVERGED";
    case TerminationType::kMaxIterations: return "MAX_ITERATIONS";
    case TerminationType::kCancelled: return "CANCELLED";
    case TerminationType::kFailed: return "FAILED";
  }
  return "UNKNOWN";
}

std::string Summary::BriefReport() const {
  return absl::StrFormat("NNSF %s after %d iterations: C %.6g -> %.6g in %.3f s (%s)",
                         TerminationTypeName(termination), iterations, initial_objective,
                         final_objective, seconds, message);
}

absl::Status CheckFiniteNonNegative(const Eigen::MatrixXd& m, std::string_view what) {
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      const double v = m(r, c);
      if (!std::isfinite(v))
        return absl::InvalidArgumentError(
            absl::StrCat(std::string(what), ": non-finite value ", v, " at row ", r, ", column ", c));
      if (v < 0)
        return absl::InvalidArgumentError(absl::StrCat(
            std::string(what), ": negative value ", v, " at row ", r, ", column ", c, " (NNSF needs X >= 0)"));
    }
  }
  return absl::OkStatus();
}

}  // namespace toonstyle::nnsf
