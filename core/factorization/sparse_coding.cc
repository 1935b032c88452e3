// Algorithm 1 of Liang, Xiao & Zhuang 2012 (Hoyer 2002 non-negative sparse
// coding), as read in shared/docs/nnsf.md section 4:
//
//   repeat until the relative decrease of C < tol, or max_iter:
//     1. U' = U - xi (U V - X) V^T
//     2. negative entries of U' set to 0
//     3. every row of U' rescaled to unit norm; U = U'
//     4. V = V .* (U^T X) ./ (U^T U V + alpha)      (paper: xi; alpha is meant)
//
//   C = 1/2 ||X - U V||_F^2 + alpha sum(V)          (Eq. 5, one character)
//
// Lines 1-3 and the sums U^T X, U^T U that line 4 and C need are one fused
// pass over X (row_pass.h). C(U', V) then follows from the trace identity
//   ||X - U V||^2 = ||X||^2 - 2 <U^T X, V> + <U^T U, V V^T>,
// which decides whether the step is accepted: an increase halves xi and
// redoes lines 1-3 (Hoyer's rule), so the recorded C never increases. The
// step rule (halving, capped growth, the Lipschitz reset) is StepSearch
// (step_search.h), shared with the loops of extended.cc. Line 4 is monotone
// for fixed U (Lee & Seung's auxiliary function); it is skipped should
// rounding make it not decrease the computed C.
#include "core/factorization/sparse_coding.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/Eigenvalues>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

#include "core/factorization/init.h"
#include "core/factorization/row_pass.h"
#include "core/factorization/step_search.h"

namespace toonstyle::nnsf {
namespace {

using internal::RowMatrix;
using internal::RowPassArgs;
using internal::RowPassResult;

struct Terms {
  double reconstruction, sparsity;
  double total() const { return reconstruction + sparsity; }
};

// C(U, V) from A = U^T X, B = U^T U (both k by ... row-major) by the trace
// identity; vvt = V V^T.
Terms Objective(const PackedMatrix& x, const RowPassResult& s, const Eigen::MatrixXd& v,
                const Eigen::MatrixXd& vvt, double alpha) {
  const int k = static_cast<int>(v.rows()), d = static_cast<int>(v.cols());
  const Eigen::Map<const RowMatrix> a(s.a.data(), k, d), b(s.b.data(), k, k);
  const double r = x.squared_norm() - 2 * (a.array() * v.array()).sum() +
                   (b.array() * vvt.array()).sum();
  return {0.5 * std::max(0.0, r), alpha * v.sum()};
}

double SpectralNorm(const Eigen::MatrixXd& vvt) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(vvt, Eigen::EigenvaluesOnly);
  return std::max(eig.eigenvalues().maxCoeff(), 1e-300);
}

struct RunSpec {
  int max_iter;
  bool update_v;           // false: lines 1-3 only (encoding with V fixed)
  std::string_view stage;  // for the callback
};

// The loop of Algorithm 1 on packed X, codes u (row-major) and v.
Summary RunAlgorithm1(const PackedMatrix& x, const NnsfOptions& o, const RunSpec& spec,
                      RowMatrix* u, Eigen::MatrixXd* v, const ProgressCallback& cb) {
  const auto start = std::chrono::steady_clock::now();
  const int k = static_cast<int>(v->rows()), d = static_cast<int>(v->cols());
  Summary summary;
  RowMatrix u_new(u->rows(), k);
  RowMatrix vt;
  Eigen::MatrixXd vvt = *v * v->transpose();
  RowPassArgs args;
  args.x = x.data().data();
  args.n = x.rows();
  args.d = d;
  args.k = k;
  args.m = vvt.data();  // symmetric, so column-major storage is row-major too
  auto pass = [&](const RowMatrix& codes, double xi, RowPassResult* out) {
    vt = v->transpose();
    args.vt = vt.data();
    args.m = vvt.data();
    args.u = codes.data();
    args.u_out = u_new.data();
    args.xi = xi;
    internal::RunRowPass(args, o.num_threads, out);
  };
  RowPassResult current, trial;  // sums at the current U, and at a trial U'
  pass(*u, -1, &current);
  Terms c = Objective(x, current, *v, vvt, o.alpha);
  summary.initial_objective = summary.final_objective = c.total();
  auto lipschitz = [&] { return 1.0 / SpectralNorm(vvt); };
  internal::StepSearch step(o, lipschitz);
  summary.termination = TerminationType::kMaxIterations;
  summary.message = absl::StrCat("reached max_iter = ", spec.max_iter);
  for (int it = 1; it <= spec.max_iter; ++it) {
    // Lines 1-3, with the step halved until C(U', V) <= C(U, V) (step_search.h).
    Terms cu = c, tried = c;
    const internal::StepOutcome line1 = step.Search(c.total(), lipschitz, [&](double xi) {
      pass(*u, xi, &trial);
      tried = Objective(x, trial, *v, vvt, o.alpha);
      return tried.total();
    });
    if (line1.accepted()) {  // the last trial is the accepted U'
      cu = tried;
      std::swap(*u, u_new);
      std::swap(current, trial);
    }  // else U stays; `current` still holds U^T X, U^T U, which V does not change
    Terms next = cu;
    if (spec.update_v) {
      // Line 4: V = V .* (U^T X) ./ (U^T U V + alpha).
      const Eigen::Map<const RowMatrix> a(current.a.data(), k, d), b(current.b.data(), k, k);
      const Eigen::MatrixXd denom = (b * *v).array() + o.alpha;
      Eigen::MatrixXd v_new =
          v->array() * a.array().max(0.0) / denom.array().max(1e-300);
      Eigen::MatrixXd vvt_new = v_new * v_new.transpose();
      const Terms t = Objective(x, current, v_new, vvt_new, o.alpha);
      if (t.total() <= cu.total() && v_new.allFinite()) {
        *v = std::move(v_new);
        vvt = std::move(vvt_new);
        next = t;
      }
    }
    if (!std::isfinite(next.total())) {
      summary.termination = TerminationType::kFailed;
      summary.message = absl::StrCat("objective became non-finite at iteration ", it);
      break;
    }
    const IterationRecord rec{it,         next.total(), next.reconstruction, next.sparsity,
                              line1.step, line1.passes};
    summary.history.push_back(rec);
    summary.iterations = it;
    const double decrease = (c.total() - next.total()) / std::max(std::abs(c.total()), 1e-300);
    c = next;
    summary.final_objective = c.total();
    if (cb && !cb(spec.stage, rec)) {
      summary.termination = TerminationType::kCancelled;
      summary.message = absl::StrCat("cancelled by the progress callback at iteration ", it);
      break;
    }
    if (decrease < o.tol) {
      summary.termination = TerminationType::kConverged;
      summary.message = absl::StrFormat("relative decrease %.3g < tol %.3g", decrease, o.tol);
      break;
    }
  }
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

absl::Status CheckRank(int k, Eigen::Index d) {
  if (d < 1) return absl::InvalidArgumentError("X has no columns");
  if (k > 4 * d || k > 1024)
    return absl::InvalidArgumentError(absl::StrCat(
        "NnsfOptions.rank = ", k, " is too large for d = ", d, " (allowed: 1..min(4d, 1024))"));
  return absl::OkStatus();
}

absl::Status CheckOptions(const NnsfOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) return absl::InvalidArgumentError(error);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PackedMatrix> PackedMatrix::Create(const Eigen::MatrixXd& x,
                                                  std::string_view what) {
  if (x.rows() == 0 || x.cols() == 0)
    return absl::InvalidArgumentError(absl::StrCat(std::string(what), " is empty (", x.rows(), " by ", x.cols(), ")"));
  if (absl::Status s = CheckFiniteNonNegative(x, what); !s.ok()) return s;
  PackedMatrix p;
  p.x_ = x;
  p.squared_norm_ = x.squaredNorm();
  return p;
}

absl::StatusOr<PackedMatrix> PackedMatrix::Create(RowMajor x, std::string_view what) {
  if (x.rows() == 0 || x.cols() == 0)
    return absl::InvalidArgumentError(absl::StrCat(std::string(what), " is empty (", x.rows(), " by ", x.cols(), ")"));
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      const double v = x(r, c);
      if (!std::isfinite(v) || v < 0)
        return absl::InvalidArgumentError(absl::StrCat(
            std::string(what), ": ", std::isfinite(v) ? "negative" : "non-finite", " value ", v, " at row ", r,
            ", column ", c));
    }
  }
  PackedMatrix p;
  p.squared_norm_ = x.squaredNorm();
  p.x_ = std::move(x);
  return p;
}

absl::StatusOr<Summary> SparseCode(const Eigen::MatrixXd& X, const NnsfOptions& options,
                                   Factors* f, const ProgressCallback& cb) {
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  absl::StatusOr<PackedMatrix> packed = PackedMatrix::Create(X, "X");
  if (!packed.ok()) return packed.status();
  return SparseCode(*packed, options, f, cb);
}

absl::StatusOr<Summary> SparseCode(const PackedMatrix& X, const NnsfOptions& options,
                                   Factors* f, const ProgressCallback& cb,
                                   std::string_view stage) {
  if (f == nullptr) return absl::InvalidArgumentError("SparseCode: factors output is null");
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  const int k = options.rank;
  if (absl::Status s = CheckRank(k, X.cols()); !s.ok()) return s;
  RowMatrix u;
  Eigen::MatrixXd v;
  if (f->U.size() == 0 && f->V.size() == 0) {
    internal::InitFactors(X, k, options.init, options.seed, &u, &v);
  } else {
    if (f->U.rows() != X.rows() || f->U.cols() != k)
      return absl::InvalidArgumentError(absl::StrCat("initial U is ", f->U.rows(), " by ", f->U.cols(),
                                                     ", expected #frames by k = ", X.rows(), " by ", k));
    if (f->V.rows() != k || f->V.cols() != X.cols())
      return absl::InvalidArgumentError(absl::StrCat("initial V is ", f->V.rows(), " by ", f->V.cols(),
                                                     ", expected k by d = ", k, " by ", X.cols()));
    if (absl::Status s = CheckFiniteNonNegative(f->U, "initial U"); !s.ok()) return s;
    if (absl::Status s = CheckFiniteNonNegative(f->V, "initial V"); !s.ok()) return s;
    u = f->U;
    v = f->V;
    internal::NormalizeRows(&u);
  }
  Summary summary = RunAlgorithm1(X, options, {options.max_iter, true, stage}, &u, &v, cb);
  f->U = u;
  f->V = std::move(v);
  return summary;
}

absl::StatusOr<Summary> EncodeFixedV(const Eigen::MatrixXd& X, const Eigen::MatrixXd& V,
                                     const NnsfOptions& options, Eigen::MatrixXd* U,
                                     const ProgressCallback& cb) {
  if (U == nullptr) return absl::InvalidArgumentError("EncodeFixedV: U output is null");
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  if (V.cols() != X.cols() || V.rows() < 1)
    return absl::InvalidArgumentError(absl::StrCat("V is ", V.rows(), " by ", V.cols(),
                                                   ", expected k by d with d = ", X.cols()));
  if (absl::Status s = CheckFiniteNonNegative(V, "V"); !s.ok()) return s;
  const int k = static_cast<int>(V.rows());
  if (absl::Status s = CheckRank(k, X.cols()); !s.ok()) return s;
  absl::StatusOr<PackedMatrix> packed = PackedMatrix::Create(X, "X");
  if (!packed.ok()) return packed.status();
  RowMatrix u = internal::RandomCodes(X.rows(), k, options.seed);
  Eigen::MatrixXd v = V;
  Summary summary =
      RunAlgorithm1(*packed, options, {options.encode_iter, false, "encode"}, &u, &v, cb);
  *U = u;
  return summary;
}

double ReconstructionTerm(const Eigen::MatrixXd& X, const Eigen::MatrixXd& U,
                          const Eigen::MatrixXd& V) {
  if (U.cols() != V.rows() || U.rows() != X.rows() || V.cols() != X.cols())
    return std::numeric_limits<double>::quiet_NaN();
  return 0.5 * (X - U * V).squaredNorm();
}

const char* KernelName() { return internal::RowPassKernelName(); }

}  // namespace toonstyle::nnsf
