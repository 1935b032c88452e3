// Algorithm 1 with the extra terms of the modes beyond the paper (nnsf.md
// section 5), in plain Eigen (the fused row pass of sparse_coding.cc only
// knows the paper's objective):
//
//   C = 1/2 ||X - U V||_F^2 + alpha sum(V)
//     + gamma/2 ||V - V_prior||_F^2                          (`proximal`)
//     + beta ||U P W^T - Y||_F^2                             (`coupled`)
//
// Each iteration:
//   1. U' = U - xi G,  G = (U V - X) V^T + 2 beta (U P W^T - Y) W P^T
//   2-3. negatives of U' set to 0, rows rescaled to unit norm; xi is chosen
//        by the step rule of Algorithm 1 (StepSearch, step_search.h, shared
//        with sparse_coding.cc): halved and retried while C(U', V) > C(U, V),
//        grown after a first-try accept up to the step_cap_fraction cap, so
//        step_rule and every step_* option act here as in paper mode;
//   4. V = V .* (U^T X + gamma V_prior) ./ (U^T U V + alpha + gamma V)
//      (the Lee-Seung auxiliary-function update of the extended V terms;
//      skipped if rounding makes it raise C);
//   every `class_refresh` iterations P (Eq. 6) and W (Eq. 8) are re-solved
//   from the current U, as nnsf.md's `coupled` reading asks. C never rises
//   from one record to the next except at such a refresh (Eq. 6 is an
//   eigen-projector, not a minimizer of C).
// With gamma = 0 and beta = 0 this is Algorithm 1 exactly.
//
// SparseCodeAligned is the same loop for mode "aligned" (coupled
// dictionaries): rows r of one code u_r each stand for a set of frames, one
// per character c in P(r), aligned in time; C = 1/2 sum_r sum_{c in P(r)}
// ||x_{c,f(r,c)} - u_r V_c||^2 + alpha sum_c sum(V_c). It never forms the
// stacked matrix: per row the gradient is u_r A_r - b_r with
// A_r = sum_{c in P(r)} V_c V_c^T and b_r = sum_{c in P(r)} x V_c^T, and C
// follows from the same quadratic form, so an iteration costs
// O(#rows |P| k d) rather than O(#rows C d k) dense products. Its step rule is
// the same StepSearch; the Lipschitz step is 1 / (C max_c ||V_c V_c^T||_2).
//
// Thread-safety: reentrant; concurrent calls must not share outputs.
#pragma once

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/factorization/nnsf_options.h"
#include "core/factorization/sparse_coding.h"

namespace toonstyle::nnsf {

struct ExtendedTerms {
  // Proximity of V to V_prior (k by d) with weight gamma > 0; null = off.
  const Eigen::MatrixXd* v_prior = nullptr;
  double gamma = 0;
  // Class term: labels (one per row of X, in [0, num_classes)) with weight
  // beta > 0; null = off. P and W are solved from U every class_refresh
  // iterations (and at the start); psi and ridge come from the options.
  const Eigen::VectorXi* labels = nullptr;
  int num_classes = 0;
  double beta = 0;
  int class_refresh = 10;
};

// The terms of C at (U, V) for the given P, W (ignored without labels).
struct ExtendedObjective {
  double reconstruction = 0;  // 1/2 ||X - U V||^2
  double sparsity = 0;        // alpha sum(V)
  double proximity = 0;       // gamma/2 ||V - V_prior||^2
  double class_term = 0;      // beta ||U P W^T - Y||^2
  double total() const { return reconstruction + sparsity + proximity + class_term; }
};

struct ClassFactors {
  Eigen::MatrixXd P;  // k by k
  Eigen::MatrixXd W;  // r by k
};

// Runs the loop above on X from f (non-empty U, V: the initialization;
// empty: options.init, seeded). `update_v = false` keeps V fixed (encoding).
// *class_factors (may be null) receives the final P and W when the class
// term is on. Errors name the matrix/field that is wrong.
absl::StatusOr<Summary> SparseCodeExtended(const Eigen::MatrixXd& X,
                                           const ExtendedTerms& terms,
                                           const NnsfOptions& options, Factors* f,
                                           const ProgressCallback& cb = {},
                                           std::string_view stage = "extended",
                                           bool update_v = true,
                                           ClassFactors* class_factors = nullptr);

// C of the extended objective, computed directly (for tests and reports).
ExtendedObjective EvaluateExtended(const Eigen::MatrixXd& X, const ExtendedTerms& terms,
                                   double alpha, const Eigen::MatrixXd& U,
                                   const Eigen::MatrixXd& V, const ClassFactors* cf);

// Mode "aligned" (see header comment). X[c]: character c's frames (#frames_c
// by d); rows: #rows by C frame indices (-1 = absent), validated by the
// caller; u: #rows by k initial codes; v: per character k by d initial
// style weights. Runs options.max_iter iterations at most.
absl::StatusOr<Summary> SparseCodeAligned(const std::vector<Eigen::MatrixXd>& X,
                                          const Eigen::MatrixXi& rows,
                                          const NnsfOptions& options, Eigen::MatrixXd* u,
                                          std::vector<Eigen::MatrixXd>* v,
                                          const ProgressCallback& cb = {},
                                          std::string_view stage = "aligned");

}  // namespace toonstyle::nnsf
