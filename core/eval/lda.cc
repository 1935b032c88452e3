// LDA projection (lda.h).
#include "core/eval/lda.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"

namespace toonstyle::eval {

absl::StatusOr<LdaProjection> LdaProjection::Fit(const Eigen::MatrixXd& features,
                                                 const std::vector<int>& labels,
                                                 double shrinkage) {
  const Eigen::Index n = features.rows(), d = features.cols();
  if (n == 0 || d == 0) return absl::InvalidArgumentError("LDA: no samples or no features");
  if (static_cast<Eigen::Index>(labels.size()) != n)
    return absl::InvalidArgumentError(
        absl::StrFormat("LDA: %d labels for %d samples", labels.size(), n));
  if (!(shrinkage > 0) || shrinkage > 1)
    return absl::InvalidArgumentError(absl::StrFormat("LDA: shrinkage %g outside (0, 1]", shrinkage));
  if (!features.allFinite()) return absl::InvalidArgumentError("LDA: non-finite feature");
  std::map<int, std::vector<Eigen::Index>> by_label;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (labels[i] < 0)
      return absl::InvalidArgumentError(absl::StrFormat("LDA: sample %d has label %d < 0", i, labels[i]));
    by_label[labels[i]].push_back(i);
  }
  if (by_label.size() < 2) return absl::InvalidArgumentError("LDA: needs at least 2 distinct labels");

  LdaProjection p;
  p.mean_ = features.colwise().mean();
  const Eigen::MatrixXd centred = features.rowwise() - p.mean_;
  p.inv_scale_.resize(d);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double sd = std::sqrt(centred.col(j).squaredNorm() / static_cast<double>(n));
    p.inv_scale_(j) = sd > 1e-12 ? 1.0 / sd : 1.0;
  }
  const Eigen::MatrixXd z = centred.array().rowwise() * p.inv_scale_.array();
  Eigen::MatrixXd sw = Eigen::MatrixXd::Zero(d, d), sb = Eigen::MatrixXd::Zero(d, d);
  for (const auto& [label, idx] : by_label) {
    Eigen::RowVectorXd mc = Eigen::RowVectorXd::Zero(d);
    for (Eigen::Index i : idx) mc += z.row(i);
    mc /= static_cast<double>(idx.size());
    for (Eigen::Index i : idx) {
      const Eigen::RowVectorXd r = z.row(i) - mc;
      sw.noalias() += r.transpose() * r;
    }
    sb.noalias() += static_cast<double>(idx.size()) * mc.transpose() * mc;  // z has mean 0
  }
  sw /= static_cast<double>(n);
  sb /= static_cast<double>(n);
  const double level = std::max(sw.trace() / static_cast<double>(d), 1e-12);
  const Eigen::MatrixXd s =
      (1 - shrinkage) * sw + shrinkage * level * Eigen::MatrixXd::Identity(d, d);
  // Generalized symmetric problem S_b v = lambda S v with v^T S v = 1.
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(sb, s);
  if (eig.info() != Eigen::Success) return absl::InternalError("LDA: eigen-decomposition failed");
  const Eigen::Index dims =
      std::min<Eigen::Index>(static_cast<Eigen::Index>(by_label.size()) - 1, d);
  p.w_.resize(d, dims);
  for (Eigen::Index k = 0; k < dims; ++k) p.w_.col(k) = eig.eigenvectors().col(d - 1 - k);  // descending
  return p;
}

Eigen::MatrixXd LdaProjection::Apply(const Eigen::MatrixXd& x) const {
  const Eigen::MatrixXd z = (x.rowwise() - mean_).array().rowwise() * inv_scale_.array();
  return z * w_;
}

}  // namespace toonstyle::eval
