// Multi-character NNSF training in paper mode (nnsf.h): pooled factorization,
// per-character Algorithm 1, then the class term of Eq. 6-8.
#include "core/factorization/nnsf.h"

#include <algorithm>
#include <chrono>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "absl/strings/str_cat.h"
#include "core/factorization/extended.h"

namespace toonstyle::nnsf {
namespace {

absl::Status CheckData(const NnsfData& data, const NnsfOptions& o) {
  if (data.X.empty()) return absl::InvalidArgumentError("NnsfData has no characters");
  if (data.labels.size() != data.X.size())
    return absl::InvalidArgumentError(absl::StrCat("NnsfData has ", data.X.size(), " X matrices but ",
                                                   data.labels.size(), " label vectors"));
  if (data.num_classes < 1)
    return absl::InvalidArgumentError(
        absl::StrCat("NnsfData.num_classes must be >= 1, got ", data.num_classes));
  if (!o.psi.empty() && static_cast<int>(o.psi.size()) != std::min(data.num_classes, o.rank))
    return absl::InvalidArgumentError(absl::StrCat("NnsfOptions.psi has ", o.psi.size(),
                                                   " weights, expected min(num_classes, rank) = ",
                                                   std::min(data.num_classes, o.rank)));
  const Eigen::Index d = data.X[0].cols();
  for (size_t c = 0; c < data.X.size(); ++c) {
    const Eigen::MatrixXd& x = data.X[c];
    if (x.rows() == 0 || x.cols() == 0)
      return absl::InvalidArgumentError(absl::StrCat("character ", c, ": X is empty"));
    if (x.cols() != d)
      return absl::InvalidArgumentError(absl::StrCat("character ", c, ": X has ", x.cols(),
                                                     " columns, character 0 has ", d));
    if (absl::Status s = CheckFiniteNonNegative(x, absl::StrCat("X of character ", c)); !s.ok())
      return s;
    const Eigen::VectorXi& y = data.labels[c];
    if (y.size() != x.rows())
      return absl::InvalidArgumentError(absl::StrCat("character ", c, ": ", y.size(),
                                                     " labels for ", x.rows(), " frames"));
    for (Eigen::Index f = 0; f < y.size(); ++f) {
      if (y(f) < 0 || y(f) >= data.num_classes)
        return absl::InvalidArgumentError(absl::StrCat("character ", c, ", frame ", f, ": label ",
                                                       y(f), " outside [0, ", data.num_classes, ")"));
    }
  }
  if (o.mode == "aligned") {
    const Eigen::MatrixXi& a = data.aligned;
    if (a.rows() == 0)
      return absl::InvalidArgumentError("mode 'aligned' needs NnsfData.aligned rows (none given)");
    if (a.cols() != static_cast<Eigen::Index>(data.X.size()))
      return absl::InvalidArgumentError(absl::StrCat("NnsfData.aligned has ", a.cols(),
                                                     " columns for ", data.X.size(), " characters"));
    std::vector<int> used(data.X.size(), 0);
    for (Eigen::Index r = 0; r < a.rows(); ++r) {
      int present = 0;
      for (Eigen::Index c = 0; c < a.cols(); ++c) {
        const int f = a(r, c);
        if (f == -1) continue;
        if (f < 0 || f >= data.X[c].rows())
          return absl::InvalidArgumentError(absl::StrCat("NnsfData.aligned row ", r, ", character ", c,
                                                         ": frame ", f, " outside [0, ",
                                                         data.X[c].rows(), ")"));
        ++present;
        ++used[c];
      }
      if (present == 0)
        return absl::InvalidArgumentError(absl::StrCat("NnsfData.aligned row ", r, " has no frame"));
    }
    for (size_t c = 0; c < used.size(); ++c) {
      if (used[c] == 0)
        return absl::InvalidArgumentError(
            absl::StrCat("NnsfData.aligned: character ", c, " appears in no row"));
    }
  }
  return absl::OkStatus();
}

absl::Status CancelledOrOk(const Summary& s, std::string_view stage);

// Mode "aligned": the masked joint factorization of the aligned rows.
absl::Status TrainAligned(const NnsfData& data, const NnsfOptions& options,
                          const Factors& pooled, NnsfModel* model, TrainSummary* summary,
                          const ProgressCallback& cb) {
  const Eigen::Index C = static_cast<Eigen::Index>(data.X.size());
  const Eigen::MatrixXi& a = data.aligned;
  const int k = options.rank;
  std::vector<Eigen::Index> offset(C + 1, 0);
  for (Eigen::Index c = 0; c < C; ++c) offset[c + 1] = offset[c] + data.X[c].rows();
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(a.rows(), k);
  for (Eigen::Index r = 0; r < a.rows(); ++r) {
    for (Eigen::Index c = 0; c < C; ++c) {
      if (a(r, c) >= 0) u.row(r) += pooled.U.row(offset[c] + a(r, c));
    }
  }
  std::vector<Eigen::MatrixXd> v(C, pooled.V);
  absl::StatusOr<Summary> s = SparseCodeAligned(data.X, a, options, &u, &v, cb, "aligned");
  if (!s.ok()) return s.status();
  if (absl::Status st = CancelledOrOk(*s, "aligned"); !st.ok()) return st;
  model->U.assign(C, {});
  model->V.assign(C, {});
  for (Eigen::Index c = 0; c < C; ++c) {
    model->V[c] = std::move(v[c]);
    // Each character's own frames encoded with its V (lines 1-3).
    absl::StatusOr<Summary> e = EncodeFixedV(data.X[c], model->V[c], options, &model->U[c]);
    if (!e.ok()) return e.status();
    summary->per_character.push_back(*std::move(e));
  }
  summary->aligned = *std::move(s);
  return absl::OkStatus();
}

absl::Status CancelledOrOk(const Summary& s, std::string_view stage) {
  if (s.termination == TerminationType::kCancelled)
    return absl::CancelledError(absl::StrCat("NNSF training cancelled during ", std::string(stage)));
  if (s.termination == TerminationType::kFailed)
    return absl::InternalError(absl::StrCat("NNSF ", std::string(stage), " failed: ", s.message));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TrainSummary> TrainNnsf(const NnsfData& data, const NnsfOptions& options,
                                       NnsfModel* model, const ProgressCallback& cb) {
  const auto start = std::chrono::steady_clock::now();
  if (model == nullptr) return absl::InvalidArgumentError("TrainNnsf: model output is null");
  std::string error;
  if (!options.IsValid(&error)) return absl::InvalidArgumentError(error);
  if (absl::Status s = CheckData(data, options); !s.ok()) return s;
  const Eigen::Index d = data.X[0].cols();
  Eigen::Index n = 0;
  for (const auto& x : data.X) n += x.rows();

  // Step 1: one factorization of every frame pooled (nnsf.md section 5).
  PackedMatrix::RowMajor pooled(n, d);
  for (Eigen::Index c = 0, row = 0; c < static_cast<Eigen::Index>(data.X.size()); ++c) {
    pooled.middleRows(row, data.X[c].rows()) = data.X[c];
    row += data.X[c].rows();
  }
  absl::StatusOr<PackedMatrix> packed = PackedMatrix::Create(std::move(pooled), "pooled X");
  if (!packed.ok()) return packed.status();
  TrainSummary summary;
  NnsfOptions pooled_options = options;
  pooled_options.max_iter = options.pooled_iter;
  Factors pooled_factors;
  absl::StatusOr<Summary> ps = SparseCode(*packed, pooled_options, &pooled_factors, cb, "pooled");
  if (!ps.ok()) return ps.status();
  summary.pooled = *std::move(ps);
  if (absl::Status s = CancelledOrOk(summary.pooled, "pooled"); !s.ok()) return s;
  model->V_pooled = pooled_factors.V;

  // Step 2: per character, starting from the pooled solution (or, in mode
  // "aligned", all characters at once on the aligned rows).
  model->U.assign(data.X.size(), {});
  model->V.assign(data.X.size(), {});
  Eigen::MatrixXd stacked(n, options.rank);
  double data_terms = 0;
  if (options.mode == "aligned") {
    if (absl::Status st = TrainAligned(data, options, pooled_factors, model, &summary, cb);
        !st.ok())
      return st;
    for (size_t c = 0, row = 0; c < data.X.size(); ++c) {
      stacked.middleRows(row, data.X[c].rows()) = model->U[c];
      data_terms += 0.5 * (data.X[c] - model->U[c] * model->V[c]).squaredNorm() +
                    options.alpha * model->V[c].sum();
      row += data.X[c].rows();
    }
  }
  // "coupled" re-solves P, W from each character's own codes as it goes
  // (extended.h); the final P, W below come from all codes stacked.
  ExtendedTerms terms;
  for (size_t c = 0, row = 0; c < data.X.size() && options.mode != "aligned"; ++c) {
    const Eigen::Index rows = data.X[c].rows();
    Factors f{pooled_factors.U.middleRows(row, rows), pooled_factors.V};
    const std::string stage = absl::StrCat("character ", c);
    absl::StatusOr<Summary> s;
    if (options.mode == "paper") {
      absl::StatusOr<PackedMatrix> xc = PackedMatrix::Create(data.X[c], stage);
      if (!xc.ok()) return xc.status();
      s = SparseCode(*xc, options, &f, cb, stage);
    } else {
      terms = ExtendedTerms{};
      if (options.mode == "coupled") {
        terms.labels = &data.labels[c];
        terms.num_classes = data.num_classes;
        terms.beta = options.beta;
        terms.class_refresh = options.class_refresh;
      } else {  // proximal
        terms.v_prior = &model->V_pooled;
        terms.gamma = options.gamma;
      }
      s = SparseCodeExtended(data.X[c], terms, options, &f, cb, stage);
    }
    if (!s.ok()) return s.status();
    if (absl::Status st = CancelledOrOk(*s, stage); !st.ok()) return st;
    // Eq. 5's data terms only: the extended objective also holds the
    // proximity or the per-character class term, which are not reported here.
    data_terms += options.mode == "paper"
                      ? s->final_objective
                      : 0.5 * (data.X[c] - f.U * f.V).squaredNorm() + options.alpha * f.V.sum();
    summary.per_character.push_back(*std::move(s));
    stacked.middleRows(row, rows) = f.U;
    model->U[c] = std::move(f.U);
    model->V[c] = std::move(f.V);
    row += rows;
  }

  // Step 3: the class term, Eq. 6 then Eq. 8, on the stacked codes.
  model->P = ClassProjector(stacked, data.num_classes, options.psi);
  const Eigen::MatrixXd u_tilde = stacked * model->P;
  Eigen::MatrixXd y(n, data.num_classes);
  for (size_t c = 0, row = 0; c < data.X.size(); ++c) {
    y.middleRows(row, data.X[c].rows()) = OneHot(data.labels[c], data.num_classes);
    row += data.X[c].rows();
  }
  model->W = SolveW(u_tilde, y, options.ridge);
  summary.class_term = (u_tilde * model->W.transpose() - y).squaredNorm();
  summary.objective = data_terms + options.beta * summary.class_term;
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (cb && !cb("class term", IterationRecord{0, summary.objective, data_terms, 0, 0}))
    return absl::CancelledError("NNSF training cancelled during class term");
  return summary;
}

Eigen::MatrixXd ClassProjector(const Eigen::MatrixXd& U_stacked, int r,
                               const std::vector<double>& psi) {
  const Eigen::Index k = U_stacked.cols();
  const Eigen::MatrixXd m =
      U_stacked.transpose() * U_stacked / std::max<double>(1.0, U_stacked.rows());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m);  // ascending eigenvalues
  const Eigen::Index top = std::clamp<Eigen::Index>(r, 0, k);
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(k, k);
  for (Eigen::Index i = 0; i < top; ++i) {
    const Eigen::VectorXd a = eig.eigenvectors().col(k - 1 - i);
    const double w = static_cast<size_t>(i) < psi.size() ? psi[i] : 1.0;
    p += w * a * a.transpose();
  }
  return p;
}

Eigen::MatrixXd SolveW(const Eigen::MatrixXd& U_tilde, const Eigen::MatrixXd& Y, double ridge) {
  const Eigen::Index k = U_tilde.cols();
  const Eigen::MatrixXd gram =
      U_tilde.transpose() * U_tilde + ridge * Eigen::MatrixXd::Identity(k, k);
  // W (U~^T U~ + eps I) = Y^T U~, solved as (U~^T U~ + eps I) W^T = U~^T Y.
  return gram.ldlt().solve(U_tilde.transpose() * Y).transpose();
}

Eigen::MatrixXd OneHot(const Eigen::VectorXi& labels, int num_classes) {
  Eigen::MatrixXd y = Eigen::MatrixXd::Zero(labels.size(), std::max(num_classes, 0));
  for (Eigen::Index f = 0; f < labels.size(); ++f)
    if (labels(f) >= 0 && labels(f) < num_classes) y(f, labels(f)) = 1;
  return y;
}

Eigen::VectorXi PredictClasses(const Eigen::MatrixXd& U, const NnsfModel& model) {
  const Eigen::MatrixXd scores = U * model.P * model.W.transpose();
  Eigen::VectorXi out(U.rows());
  for (Eigen::Index f = 0; f < U.rows(); ++f) scores.row(f).maxCoeff(&out(f));
  return out;
}

Eigen::MatrixXd TranslateCodes(const Eigen::MatrixXd& U_src, const Eigen::MatrixXd& V_tgt) {
  return U_src * V_tgt;
}

}  // namespace toonstyle::nnsf
