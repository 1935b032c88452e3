#include "core/eval/clip_features.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"

namespace toonstyle::eval {
namespace {

absl::Status CheckFinite(const Eigen::MatrixXd& m, const char* what) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      if (!std::isfinite(m(i, c))) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: row %d column %d is not finite", what, i, c));
      }
    }
  }
  return absl::OkStatus();
}

// Eigenvalues and vectors of the symmetric part of s; fails when s is clearly
// indefinite (a negative eigenvalue beyond rounding of its largest one).
absl::StatusOr<Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>> PsdEigen(
    const Eigen::MatrixXd& s, const char* name) {
  const Eigen::MatrixXd sym = 0.5 * (s + s.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sym);
  if (eig.info() != Eigen::Success) {
    return absl::InternalError(
        absl::StrFormat("Frechet: eigen-decomposition of %s failed", name));
  }
  const double largest = eig.eigenvalues().cwiseAbs().maxCoeff();
  const double smallest = eig.eigenvalues().minCoeff();
  if (smallest < -1e-9 * std::max(1.0, largest)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "Frechet: %s is not positive semi-definite (eigenvalue %g)", name,
        smallest));
  }
  return eig;
}

}  // namespace

double DominantFrequency(const Eigen::MatrixXd& trajectory, double fps) {
  const Eigen::Index n = trajectory.rows();
  if (n < 4) return 0.0;
  const Eigen::MatrixXd c =
      trajectory.rowwise() - trajectory.colwise().mean();
  const double r0 = c.squaredNorm();
  // Rounding of the mean leaves ~1e-16 relative residue on a static joint.
  if (r0 <= 1e-24 * static_cast<double>(n) + 1e-20 * trajectory.squaredNorm()) {
    return 0.0;
  }
  const Eigen::Index max_lag = n / 2;
  std::vector<double> r(max_lag + 2, 0.0);
  for (Eigen::Index lag = 0; lag < static_cast<Eigen::Index>(r.size()); ++lag) {
    const Eigen::Index len = n - lag;
    r[lag] = (c.topRows(len).array() * c.bottomRows(len).array()).sum() / r0;
  }
  Eigen::Index start = 1;
  while (start <= max_lag && r[start] > 0.0) ++start;
  if (start > max_lag) return 0.0;  // never decorrelates: no period in range
  Eigen::Index best = -1;
  for (Eigen::Index lag = std::max<Eigen::Index>(start, 1); lag <= max_lag;
       ++lag) {
    const bool local_max = r[lag] >= r[lag - 1] && r[lag] > r[lag + 1];
    if (local_max && (best < 0 || r[lag] > r[best])) best = lag;
  }
  if (best < 0 || r[best] <= 0.0) return 0.0;
  const double y0 = r[best - 1], y1 = r[best], y2 = r[best + 1];
  const double denom = y0 - 2.0 * y1 + y2;
  double shift = 0.0;
  if (denom < 0.0) shift = std::clamp(0.5 * (y0 - y2) / denom, -0.5, 0.5);
  return fps / (static_cast<double>(best) + shift);
}

absl::StatusOr<Eigen::VectorXd> ClipDescriptor(const Eigen::MatrixXd& frames,
                                               double fps,
                                               const Eigen::MatrixXd* root) {
  if (frames.cols() != kFeatureDim || frames.rows() == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "ClipDescriptor: clip is %d by %d; expected #frames (>= 1) by %d",
        frames.rows(), frames.cols(), kFeatureDim));
  }
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("ClipDescriptor: fps is %g; must be positive", fps));
  }
  if (absl::Status s = CheckFinite(frames, "ClipDescriptor"); !s.ok()) return s;
  if (root != nullptr && root->size() > 0) {
    if (root->rows() != frames.rows() || root->cols() != 2) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "ClipDescriptor: root is %d by %d; expected %d by 2", root->rows(),
          root->cols(), frames.rows()));
    }
    if (absl::Status s = CheckFinite(*root, "ClipDescriptor root"); !s.ok()) return s;
  }

  const Eigen::Index n = frames.rows();
  Eigen::VectorXd out = Eigen::VectorXd::Zero(kDescriptorDim);
  const Eigen::RowVectorXd mean = frames.colwise().mean();
  out.segment(kDescriptorMeanOffset, kFeatureDim) = mean.transpose();
  const Eigen::MatrixXd centred = frames.rowwise() - mean;
  out.segment(kDescriptorStdOffset, kFeatureDim) =
      (centred.colwise().squaredNorm() / static_cast<double>(n))
          .cwiseSqrt()
          .transpose();
  if (n >= 2) {
    for (int j = 0; j < kNumJoints; ++j) {
      double sum = 0.0;
      for (Eigen::Index t = 1; t < n; ++t) {
        sum += (frames.block(t, 2 * j, 1, 2) - frames.block(t - 1, 2 * j, 1, 2))
                   .norm();
      }
      out(kDescriptorSpeedOffset + j) = sum * fps / static_cast<double>(n - 1);
    }
  }
  const int pelvis = Index(Joint::kPelvis);
  for (size_t q = 0; q < kFrequencyJoints.size(); ++q) {
    const int j = Index(kFrequencyJoints[q]);
    const Eigen::MatrixXd relative =
        frames.middleCols(2 * j, 2) - frames.middleCols(2 * pelvis, 2);
    out(kDescriptorFrequencyOffset + static_cast<int>(q)) =
        DominantFrequency(relative, fps);
  }
  if (root != nullptr && root->size() > 0 && n >= 2) {
    const Eigen::RowVector2d travel = root->row(n - 1) - root->row(0);
    out.segment(kDescriptorRootOffset, 2) =
        (travel * fps / static_cast<double>(n - 1)).transpose();
  }
  return out;
}

absl::StatusOr<Gaussian> GaussianStats(const Eigen::MatrixXd& samples,
                                       const GaussianStatsOptions& options) {
  if (samples.rows() == 0 || samples.cols() == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "GaussianStats: no samples (%d by %d)", samples.rows(),
        samples.cols()));
  }
  if (!(options.ridge >= 0.0) || !std::isfinite(options.ridge)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "GaussianStats: ridge is %g; must be >= 0", options.ridge));
  }
  if (absl::Status s = CheckFinite(samples, "GaussianStats"); !s.ok()) return s;
  Gaussian g;
  g.mean = samples.colwise().mean().transpose();
  const Eigen::MatrixXd centred = samples.rowwise() - g.mean.transpose();
  const Eigen::Index n = samples.rows();
  g.covariance = n > 1 ? Eigen::MatrixXd(centred.transpose() * centred /
                                         static_cast<double>(n - 1))
                       : Eigen::MatrixXd::Zero(samples.cols(), samples.cols());
  g.covariance.diagonal().array() += options.ridge;
  return g;
}

absl::StatusOr<double> FrechetDistance(const Eigen::VectorXd& mu1,
                                       const Eigen::MatrixXd& s1,
                                       const Eigen::VectorXd& mu2,
                                       const Eigen::MatrixXd& s2) {
  const Eigen::Index d = mu1.size();
  if (d == 0 || mu2.size() != d || s1.rows() != d || s1.cols() != d ||
      s2.rows() != d || s2.cols() != d) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "Frechet: sizes disagree: mu1 %d, S1 %dx%d, mu2 %d, S2 %dx%d", d,
        s1.rows(), s1.cols(), mu2.size(), s2.rows(), s2.cols()));
  }
  if (absl::Status s = CheckFinite(mu1, "Frechet mu1"); !s.ok()) return s;
  if (absl::Status s = CheckFinite(mu2, "Frechet mu2"); !s.ok()) return s;
  if (absl::Status s = CheckFinite(s1, "Frechet S1"); !s.ok()) return s;
  if (absl::Status s = CheckFinite(s2, "Frechet S2"); !s.ok()) return s;

  auto eig1 = PsdEigen(s1, "S1");
  if (!eig1.ok()) return eig1.status();
  auto eig2 = PsdEigen(s2, "S2");
  if (!eig2.ok()) return eig2.status();
  const Eigen::VectorXd lambda1 = eig1->eigenvalues().cwiseMax(0.0);
  const Eigen::MatrixXd root1 = eig1->eigenvectors() *
                                lambda1.cwiseSqrt().asDiagonal() *
                                eig1->eigenvectors().transpose();
  const Eigen::MatrixXd sym2 = 0.5 * (s2 + s2.transpose());
  const Eigen::MatrixXd m = root1 * sym2 * root1;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_m(
      0.5 * (m + m.transpose()), Eigen::EigenvaluesOnly);
  if (eig_m.info() != Eigen::Success) {
    return absl::InternalError(
        "Frechet: eigen-decomposition of S1^1/2 S2 S1^1/2 failed");
  }
  const double trace_root = eig_m.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
  const double distance = (mu1 - mu2).squaredNorm() + lambda1.sum() +
                          eig2->eigenvalues().cwiseMax(0.0).sum() -
                          2.0 * trace_root;
  return std::max(0.0, distance);
}

absl::StatusOr<double> FrechetDistance(const Gaussian& g1, const Gaussian& g2) {
  return FrechetDistance(g1.mean, g1.covariance, g2.mean, g2.covariance);
}

}  // namespace toonstyle::eval
