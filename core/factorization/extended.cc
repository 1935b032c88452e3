// The extended Algorithm 1 of extended.h.
#include "core/factorization/extended.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "absl/strings/str_cat.h"
#include "core/factorization/init.h"
#include "core/factorization/nnsf.h"
#include "core/factorization/step_search.h"

namespace toonstyle::nnsf {
namespace {

double SpectralNorm(const Eigen::MatrixXd& vvt) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(vvt, Eigen::EigenvaluesOnly);
  return std::max(eig.eigenvalues().maxCoeff(), 1e-300);
}

void NormalizeRowsCm(Eigen::MatrixXd* u) {
  const double uniform = 1.0 / std::sqrt(static_cast<double>(u->cols()));
  for (Eigen::Index i = 0; i < u->rows(); ++i) {
    const double n = u->row(i).norm();
    if (n > 0) {
      u->row(i) /= n;
    } else {
      u->row(i).setConstant(uniform);
    }
  }
}

absl::Status CheckTerms(const Eigen::MatrixXd& X, const ExtendedTerms& t, int k) {
  if (t.v_prior != nullptr) {
    if (t.v_prior->rows() != k || t.v_prior->cols() != X.cols())
      return absl::InvalidArgumentError(absl::StrCat("V_prior is ", t.v_prior->rows(), " by ",
                                                     t.v_prior->cols(), ", expected ", k,
                                                     " by ", X.cols()));
    if (absl::Status s = CheckFiniteNonNegative(*t.v_prior, "V_prior"); !s.ok()) return s;
    if (!std::isfinite(t.gamma) || t.gamma < 0)
      return absl::InvalidArgumentError(absl::StrCat("gamma must be finite and >= 0, got ", t.gamma));
  }
  if (t.labels != nullptr) {
    if (t.labels->size() != X.rows())
      return absl::InvalidArgumentError(
          absl::StrCat(t.labels->size(), " labels for ", X.rows(), " rows of X"));
    if (t.num_classes < 1)
      return absl::InvalidArgumentError("class term needs num_classes >= 1");
    for (Eigen::Index i = 0; i < t.labels->size(); ++i) {
      if ((*t.labels)(i) < 0 || (*t.labels)(i) >= t.num_classes)
        return absl::InvalidArgumentError(absl::StrCat("label ", (*t.labels)(i), " of row ", i,
                                                       " outside [0, ", t.num_classes, ")"));
    }
    if (!std::isfinite(t.beta) || t.beta < 0)
      return absl::InvalidArgumentError(absl::StrCat("beta must be finite and >= 0, got ", t.beta));
    if (t.class_refresh < 1)
      return absl::InvalidArgumentError(
          absl::StrCat("class_refresh must be >= 1, got ", t.class_refresh));
  }
  return absl::OkStatus();
}

struct Context {
  const Eigen::MatrixXd& X;
  const ExtendedTerms& t;
  Eigen::MatrixXd Y;      // one-hot labels (class term on)
  bool class_on = false;
  bool prior_on = false;
};

ClassFactors SolveClass(const Context& c, const Eigen::MatrixXd& U, const NnsfOptions& o) {
  ClassFactors cf;
  cf.P = ClassProjector(U, c.t.num_classes, o.psi);
  cf.W = SolveW(U * cf.P, c.Y, o.ridge);
  return cf;
}

}  // namespace

ExtendedObjective EvaluateExtended(const Eigen::MatrixXd& X, const ExtendedTerms& t, double alpha,
                                   const Eigen::MatrixXd& U, const Eigen::MatrixXd& V,
                                   const ClassFactors* cf) {
  ExtendedObjective out;
  const Eigen::MatrixXd r = X - U * V;
  out.reconstruction = 0.5 * r.squaredNorm();
  out.sparsity = alpha * V.sum();
  if (t.v_prior != nullptr) out.proximity = 0.5 * t.gamma * (V - *t.v_prior).squaredNorm();
  if (t.labels != nullptr && cf != nullptr && cf->P.size() > 0) {
    const Eigen::MatrixXd y = OneHot(*t.labels, t.num_classes);
    out.class_term = t.beta * (U * cf->P * cf->W.transpose() - y).squaredNorm();
  }
  return out;
}

absl::StatusOr<Summary> SparseCodeExtended(const Eigen::MatrixXd& X, const ExtendedTerms& terms,
                                           const NnsfOptions& o, Factors* f,
                                           const ProgressCallback& cb, std::string_view stage,
                                           bool update_v, ClassFactors* class_factors) {
  const auto start = std::chrono::steady_clock::now();
  if (f == nullptr) return absl::InvalidArgumentError("SparseCodeExtended: factors output is null");
  std::string error;
  if (!o.IsValid(&error)) return absl::InvalidArgumentError(error);
  if (X.rows() == 0 || X.cols() == 0) return absl::InvalidArgumentError("X is empty");
  if (absl::Status s = CheckFiniteNonNegative(X, "X"); !s.ok()) return s;
  const int k = o.rank;
  if (f->U.size() == 0 || f->V.size() == 0) {
    if (!update_v) return absl::InvalidArgumentError("encoding needs V");
    absl::StatusOr<PackedMatrix> packed = PackedMatrix::Create(X, "X");
    if (!packed.ok()) return packed.status();
    internal::RowMatrix u;
    internal::InitFactors(*packed, k, o.init, o.seed, &u, &f->V);
    f->U = u;
  } else if (f->U.rows() != X.rows() || f->U.cols() != f->V.rows() || f->V.cols() != X.cols()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "initial factors: U is ", f->U.rows(), " by ", f->U.cols(), ", V is ", f->V.rows(),
        " by ", f->V.cols(), ", X is ", X.rows(), " by ", X.cols()));
  }
  if (update_v && f->V.rows() != k)
    return absl::InvalidArgumentError(absl::StrCat("V has ", f->V.rows(), " rows, rank is ", k));
  if (absl::Status s = CheckFiniteNonNegative(f->U, "initial U"); !s.ok()) return s;
  if (absl::Status s = CheckFiniteNonNegative(f->V, "initial V"); !s.ok()) return s;
  if (absl::Status s = CheckTerms(X, terms, static_cast<int>(f->V.rows())); !s.ok()) return s;

  Context ctx{X, terms, {}, terms.labels != nullptr && terms.beta > 0,
              terms.v_prior != nullptr && terms.gamma > 0};
  if (ctx.class_on) ctx.Y = OneHot(*terms.labels, terms.num_classes);
  Eigen::MatrixXd& U = f->U;
  Eigen::MatrixXd& V = f->V;
  NormalizeRowsCm(&U);

  ClassFactors cf;
  if (ctx.class_on) cf = SolveClass(ctx, U, o);
  // Everything C and its gradient need, from k by k grams and n by k
  // products (the trace identity), so a trial step costs O(n k^2), not
  // O(n k d):
  //   ||X - U V||^2 = ||X||^2 - 2 <U, X V^T> + <U, U V V^T>
  //   ||U P W^T - Y||^2 = <U, U Q> - 2 <U, Y W P^T> + n,  Q = P W^T W P^T.
  const double x_norm = X.squaredNorm();
  Eigen::MatrixXd xvt, vvt, q, ywp, uq, uvvt;
  double v_terms = 0;  // sparsity + proximity at the current V
  auto set_v = [&](const Eigen::MatrixXd& v) {
    xvt.noalias() = X * v.transpose();
    vvt.noalias() = v * v.transpose();
    v_terms = o.alpha * v.sum() +
              (ctx.prior_on ? 0.5 * terms.gamma * (v - *terms.v_prior).squaredNorm() : 0.0);
  };
  auto set_class = [&]() {
    if (!ctx.class_on) return;
    const Eigen::MatrixXd wp = cf.W * cf.P.transpose();  // r by k
    q.noalias() = wp.transpose() * wp;
    ywp.resize(X.rows(), k);
    for (Eigen::Index i = 0; i < X.rows(); ++i) ywp.row(i) = wp.row((*terms.labels)(i));
  };
  // C at codes u for the current V and class factors; fills u V V^T and u Q.
  auto objective = [&](const Eigen::MatrixXd& u, Eigen::MatrixXd* u_vvt, Eigen::MatrixXd* u_q) {
    ExtendedObjective out;
    u_vvt->noalias() = u * vvt;
    out.reconstruction =
        0.5 * std::max(0.0, x_norm - 2 * (u.array() * xvt.array()).sum() +
                                (u.array() * u_vvt->array()).sum());
    out.sparsity = o.alpha * V.sum();
    out.proximity = v_terms - out.sparsity;
    if (ctx.class_on) {
      u_q->noalias() = u * q;
      out.class_term = terms.beta * std::max(0.0, (u.array() * u_q->array()).sum() -
                                                      2 * (u.array() * ywp.array()).sum() +
                                                      static_cast<double>(u.rows()));
    }
    return out;
  };
  set_v(V);
  set_class();
  ExtendedObjective c = objective(U, &uvvt, &uq);
  Summary summary;
  summary.initial_objective = summary.final_objective = c.total();
  summary.termination = TerminationType::kMaxIterations;
  const int max_iter = update_v ? o.max_iter : o.encode_iter;
  summary.message = absl::StrCat("reached max_iter = ", max_iter);
  auto lipschitz = [&] { return 1.0 / SpectralNorm(vvt); };
  internal::StepSearch step(o, lipschitz);
  Eigen::MatrixXd trial, trial_vvt, trial_q;
  for (int it = 1; it <= max_iter; ++it) {
    // Line 1 gradient: (U V - X) V^T + 2 beta (U P W^T - Y) W P^T.
    Eigen::MatrixXd grad = uvvt - xvt;
    if (ctx.class_on) grad += 2 * terms.beta * (uq - ywp);
    // Lines 1-3 with the step rule of step_search.h.
    ExtendedObjective cu = c, tried = c;
    const internal::StepOutcome line1 = step.Search(c.total(), lipschitz, [&](double xi) {
      trial = (U - xi * grad).cwiseMax(0.0);
      NormalizeRowsCm(&trial);
      tried = objective(trial, &trial_vvt, &trial_q);
      return tried.total();
    });
    if (line1.accepted()) {  // the last trial is the accepted U'
      cu = tried;
      U.swap(trial);
      uvvt.swap(trial_vvt);
      uq.swap(trial_q);
    }
    // Line 4.
    ExtendedObjective cv = cu;
    if (update_v) {
      Eigen::MatrixXd num = U.transpose() * X;
      Eigen::MatrixXd den = (U.transpose() * U) * V;
      den.array() += o.alpha;
      if (ctx.prior_on) {
        num += terms.gamma * *terms.v_prior;
        den += terms.gamma * V;
      }
      Eigen::MatrixXd v_new = V.array() * num.array() / den.array().max(1e-300);
      Eigen::MatrixXd v_old = V;
      V.swap(v_new);
      set_v(V);
      const ExtendedObjective t = objective(U, &uvvt, &uq);
      if (t.total() <= cu.total()) {
        cv = t;
      } else {  // rounding made it worse: keep the old V
        V.swap(v_old);
        set_v(V);
        cv = objective(U, &uvvt, &uq);
      }
    }
    bool refreshed = false;
    if (ctx.class_on && it % terms.class_refresh == 0) {
      cf = SolveClass(ctx, U, o);
      set_class();
      cv = objective(U, &uvvt, &uq);
      refreshed = true;  // C may rise here: P (Eq. 6) is not a minimizer
    }
    const double prev = c.total();
    c = cv;
    IterationRecord rec{it, c.total(), c.reconstruction, c.sparsity, line1.step, line1.passes};
    summary.history.push_back(rec);
    summary.iterations = it;
    summary.final_objective = c.total();
    if (cb && !cb(stage, rec)) {
      summary.termination = TerminationType::kCancelled;
      summary.message = "cancelled by the progress callback";
      break;
    }
    if (!refreshed && prev > 0 && (prev - c.total()) / prev < o.tol && it > 1) {
      summary.termination = TerminationType::kConverged;
      summary.message = absl::StrCat("relative decrease below tol = ", o.tol);
      break;
    }
  }
  if (class_factors != nullptr && ctx.class_on) *class_factors = cf;
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace toonstyle::nnsf

namespace toonstyle::nnsf {
namespace {

// Per-iteration sums of the aligned problem.
struct AlignedState {
  std::vector<Eigen::MatrixXd> vvt;  // V_c V_c^T
  Eigen::MatrixXd b;                 // #rows by k: sum_c x V_c^T
  double x_norm = 0;                 // sum of |x|^2 over every (row, c)
};

}  // namespace

absl::StatusOr<Summary> SparseCodeAligned(const std::vector<Eigen::MatrixXd>& X,
                                          const Eigen::MatrixXi& rows,
                                          const NnsfOptions& o, Eigen::MatrixXd* u,
                                          std::vector<Eigen::MatrixXd>* v,
                                          const ProgressCallback& cb, std::string_view stage) {
  const auto start = std::chrono::steady_clock::now();
  const int C = static_cast<int>(X.size());
  const int k = o.rank;
  const Eigen::Index R = rows.rows();
  if (u == nullptr || v == nullptr) return absl::InvalidArgumentError("aligned: null output");
  if (rows.cols() != C || u->rows() != R || u->cols() != k || static_cast<int>(v->size()) != C)
    return absl::InvalidArgumentError("aligned: inconsistent shapes of rows, U and V");
  const Eigen::Index d = X.empty() ? 0 : X[0].cols();
  for (int c = 0; c < C; ++c) {
    if ((*v)[c].rows() != k || (*v)[c].cols() != d)
      return absl::InvalidArgumentError(absl::StrCat("aligned: V of character ", c, " is not ", k, " by ", d));
  }
  // Per character: the rows it appears in and its frames there, gathered.
  std::vector<std::vector<Eigen::Index>> row_of(C);
  std::vector<Eigen::MatrixXd> xs(C);
  double x_norm = 0;
  for (int c = 0; c < C; ++c) {
    for (Eigen::Index r = 0; r < R; ++r) {
      if (rows(r, c) >= 0) row_of[c].push_back(r);
    }
    xs[c].resize(static_cast<Eigen::Index>(row_of[c].size()), d);
    for (size_t i = 0; i < row_of[c].size(); ++i) xs[c].row(i) = X[c].row(rows(row_of[c][i], c));
    x_norm += xs[c].squaredNorm();
  }
  Eigen::MatrixXd& U = *u;
  NormalizeRowsCm(&U);

  AlignedState st;
  auto refresh = [&]() {
    st.vvt.resize(C);
    st.b = Eigen::MatrixXd::Zero(R, k);
    for (int c = 0; c < C; ++c) {
      st.vvt[c] = (*v)[c] * (*v)[c].transpose();
      const Eigen::MatrixXd xv = xs[c] * (*v)[c].transpose();
      for (size_t i = 0; i < row_of[c].size(); ++i) st.b.row(row_of[c][i]) += xv.row(i);
    }
  };
  // A_r u_r^T for every row (#rows by k), and the reconstruction term.
  auto quad = [&](const Eigen::MatrixXd& codes, Eigen::MatrixXd* au) {
    au->setZero(R, k);
    Eigen::MatrixXd gathered, product;
    for (int c = 0; c < C; ++c) {
      // Gather the rows character c appears in, one GEMM, scatter back.
      gathered.resize(static_cast<Eigen::Index>(row_of[c].size()), k);
      for (size_t i = 0; i < row_of[c].size(); ++i) gathered.row(i) = codes.row(row_of[c][i]);
      product.noalias() = gathered * st.vvt[c];
      for (size_t i = 0; i < row_of[c].size(); ++i) au->row(row_of[c][i]) += product.row(i);
    }
    const double q = (codes.array() * au->array()).sum();
    const double lin = (codes.array() * st.b.array()).sum();
    return 0.5 * std::max(0.0, x_norm - 2 * lin + q);
  };
  auto sparsity = [&]() {
    double s = 0;
    for (const auto& m : *v) s += m.sum();
    return o.alpha * s;
  };
  refresh();
  Eigen::MatrixXd au, au_trial, trial;
  double recon = quad(U, &au);
  double c_total = recon + sparsity();
  Summary summary;
  summary.initial_objective = summary.final_objective = c_total;
  summary.termination = TerminationType::kMaxIterations;
  summary.message = absl::StrCat("reached max_iter = ", o.max_iter);
  auto lipschitz = [&]() {
    double m = 1e-300;
    for (const auto& g : st.vvt) m = std::max(m, SpectralNorm(g));
    return 1.0 / (m * std::max(1, C));
  };
  internal::StepSearch step(o, lipschitz);
  for (int it = 1; it <= o.max_iter; ++it) {
    const Eigen::MatrixXd grad = au - st.b;
    const double sp = sparsity();  // V is fixed in lines 1-3
    // Lines 1-3 with the step rule of step_search.h.
    double recon_u = recon, recon_tried = recon;
    const internal::StepOutcome line1 = step.Search(c_total, lipschitz, [&](double xi) {
      trial = (U - xi * grad).cwiseMax(0.0);
      NormalizeRowsCm(&trial);
      recon_tried = quad(trial, &au_trial);
      return recon_tried + sp;
    });
    if (line1.accepted()) {  // the last trial is the accepted U'
      recon_u = recon_tried;
      U.swap(trial);
      au.swap(au_trial);
    }
    // Line 4 for every V_c on the rows it appears in; kept only if C drops.
    std::vector<Eigen::MatrixXd> v_old = *v;
    for (int c = 0; c < C; ++c) {
      Eigen::MatrixXd uc(static_cast<Eigen::Index>(row_of[c].size()), k);
      for (size_t i = 0; i < row_of[c].size(); ++i) uc.row(i) = U.row(row_of[c][i]);
      const Eigen::MatrixXd num = uc.transpose() * xs[c];
      Eigen::MatrixXd den = (uc.transpose() * uc) * (*v)[c];
      den.array() += o.alpha;
      (*v)[c] = ((*v)[c].array() * num.array() / den.array().max(1e-300)).matrix();
    }
    refresh();
    double recon_v = quad(U, &au);
    double total = recon_v + sparsity();
    if (total > recon_u + sp) {  // rounding: undo
      *v = std::move(v_old);
      refresh();
      recon_v = quad(U, &au);
      total = recon_v + sparsity();
    }
    const double prev = c_total;
    recon = recon_v;
    c_total = total;
    IterationRecord rec{it, c_total, recon, c_total - recon, line1.step, line1.passes};
    summary.history.push_back(rec);
    summary.iterations = it;
    summary.final_objective = c_total;
    if (cb && !cb(stage, rec)) {
      summary.termination = TerminationType::kCancelled;
      summary.message = "cancelled by the progress callback";
      break;
    }
    if (it > 1 && prev > 0 && (prev - c_total) / prev < o.tol) {
      summary.termination = TerminationType::kConverged;
      summary.message = absl::StrCat("relative decrease below tol = ", o.tol);
      break;
    }
  }
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace toonstyle::nnsf
