// The dynamics descriptor (dynamics_features.h).
#include "core/eval/dynamics_features.h"

#include <cmath>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"
#include "core/eval/bone_angles.h"

namespace toonstyle::eval {
namespace {

// Pelvis-relative velocity of joint j, #frames-1 by 2, per second.
Eigen::MatrixXd Velocity(const Eigen::MatrixXd& p, int j, double fps) {
  const Eigen::Index n = p.rows();
  Eigen::MatrixXd v(n - 1, 2);
  for (Eigen::Index t = 1; t < n; ++t) {
    for (int c = 0; c < 2; ++c) {
      v(t - 1, c) = fps * ((p(t, 2 * j + c) - p(t, c)) - (p(t - 1, 2 * j + c) - p(t - 1, c)));
    }
  }
  return v;
}

// Power of the (Hann-windowed, centred) columns of v in each band, summed
// over columns.
std::array<double, kNumBands> BandPower(const Eigen::MatrixXd& v, double fps) {
  std::array<double, kNumBands> out{};
  const Eigen::Index n = v.rows();
  if (n < 4) return out;
  Eigen::MatrixXd w = v.rowwise() - v.colwise().mean();
  for (Eigen::Index t = 0; t < n; ++t) w.row(t) *= 0.5 - 0.5 * std::cos(2 * M_PI * t / (n - 1));
  const double df = fps / static_cast<double>(n);
  // exp(-2 pi i m / n) for m = k t mod n: one table instead of n^2 sin/cos.
  Eigen::VectorXd cs(n), sn(n);
  for (Eigen::Index m = 0; m < n; ++m) {
    cs(m) = std::cos(2 * M_PI * static_cast<double>(m) / static_cast<double>(n));
    sn(m) = -std::sin(2 * M_PI * static_cast<double>(m) / static_cast<double>(n));
  }
  for (Eigen::Index k = 1; k <= n / 2; ++k) {
    const double f = k * df;
    int band = -1;
    for (int b = 0; b < kNumBands; ++b) {
      if (f >= kBandEdgesHz[b] && f < kBandEdgesHz[b + 1]) band = b;
    }
    if (band < 0) continue;
    for (Eigen::Index c = 0; c < w.cols(); ++c) {
      double re = 0, im = 0;
      for (Eigen::Index t = 0, m = 0; t < n; ++t, m = (m + k) % n) {
        re += w(t, c) * cs(m);
        im += w(t, c) * sn(m);
      }
      out[band] += re * re + im * im;
    }
  }
  return out;
}

// Normalized cross-correlation sum_t <a_t, b_{t+lag}> / (|a| |b|) of the
// centred rows of a and b over their overlap; 0 if either is still or the
// lag leaves less than half the clip.
double CrossCorrelation(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, int lag) {
  const Eigen::Index n = a.rows();
  if (std::abs(lag) * 2 > n) return 0;
  const Eigen::MatrixXd ca = a.rowwise() - a.colwise().mean();
  const Eigen::MatrixXd cb = b.rowwise() - b.colwise().mean();
  const double na = ca.norm(), nb = cb.norm();
  if (na <= 1e-12 || nb <= 1e-12) return 0;
  const Eigen::Index len = n - std::abs(lag);
  const Eigen::Index sa = lag >= 0 ? 0 : -lag, sb = lag >= 0 ? lag : 0;
  return (ca.middleRows(sa, len).array() * cb.middleRows(sb, len).array()).sum() / (na * nb);
}

}  // namespace

absl::StatusOr<Eigen::VectorXd> DynamicsDescriptor(const Eigen::MatrixXd& frames, double fps,
                                                   const Eigen::MatrixXd* root) {
  if (frames.cols() != kFeatureDim)
    return absl::InvalidArgumentError(
        absl::StrFormat("dynamics descriptor: clip has %d columns, expected %d", frames.cols(), kFeatureDim));
  if (frames.rows() < 2)
    return absl::InvalidArgumentError(
        absl::StrFormat("dynamics descriptor: clip has %d frames, need >= 2", frames.rows()));
  if (!(fps > 0) || !std::isfinite(fps))
    return absl::InvalidArgumentError(absl::StrFormat("dynamics descriptor: fps %g is not positive", fps));
  if (!frames.allFinite())
    return absl::InvalidArgumentError("dynamics descriptor: clip has a non-finite entry");
  if (root != nullptr && root->size() > 0 &&
      (root->rows() != frames.rows() || root->cols() != 2 || !root->allFinite()))
    return absl::InvalidArgumentError(absl::StrFormat(
        "dynamics descriptor: root is %d by %d (finite #frames by 2 expected)", root->rows(), root->cols()));
  Eigen::VectorXd out = Eigen::VectorXd::Zero(kDynamicsDim);
  std::array<Eigen::MatrixXd, kSpectrumJoints.size()> vel;
  std::array<double, kSpectrumJoints.size()> total{};
  double all = 0;
  for (size_t i = 0; i < kSpectrumJoints.size(); ++i) {
    vel[i] = Velocity(frames, Index(kSpectrumJoints[i]), fps);
    const std::array<double, kNumBands> p = BandPower(vel[i], fps);
    for (double x : p) total[i] += x;
    all += total[i];
    for (int b = 0; b < kNumBands; ++b) {
      out(kDynSpectrumOffset + kNumBands * static_cast<int>(i) + b) =
          total[i] > 0 ? p[b] / total[i] : 1.0 / kNumBands;
    }
  }
  for (size_t i = 0; i < kSpectrumJoints.size(); ++i) {
    out(kDynActivityOffset + static_cast<int>(i)) =
        all > 0 ? total[i] / all : 1.0 / static_cast<double>(kSpectrumJoints.size());
  }
  for (size_t p = 0; p < kLimbPairs.size(); ++p) {
    const Eigen::MatrixXd a = Velocity(frames, Index(kLimbPairs[p].first), fps);
    const Eigen::MatrixXd b = Velocity(frames, Index(kLimbPairs[p].second), fps);
    for (size_t l = 0; l < kCoordinationLagsS.size(); ++l) {
      const int lag = static_cast<int>(std::lround(kCoordinationLagsS[l] * fps));
      out(kDynCoordinationOffset + 3 * static_cast<int>(p) + static_cast<int>(l)) = CrossCorrelation(a, b, lag);
    }
  }
  // Angles unwrapped over time so the autocorrelation sees their motion, not
  // jumps at +-pi.
  Eigen::MatrixXd ang = RelativeAngles(frames);
  for (Eigen::Index t = 1; t < ang.rows(); ++t) {
    for (Eigen::Index c = 0; c < ang.cols(); ++c) {
      ang(t, c) = ang(t - 1, c) + std::remainder(ang(t, c) - ang(t - 1, c), 2 * M_PI);
    }
  }
  for (int i = 0; i < kNumRelativeAngles; ++i) {
    for (size_t l = 0; l < kAngleLagsS.size(); ++l) {
      const int lag = static_cast<int>(std::lround(kAngleLagsS[l] * fps));
      out(kDynAngleOffset + 2 * i + static_cast<int>(l)) =
          CrossCorrelation(ang.col(i), ang.col(i), lag);
    }
  }
  if (root != nullptr && root->rows() == frames.rows()) {
    Eigen::RowVector2d mean_v = Eigen::RowVector2d::Zero();
    double speed = 0;
    for (Eigen::Index t = 1; t < root->rows(); ++t) {
      const Eigen::RowVector2d v = root->row(t) - root->row(t - 1);
      mean_v += v;
      speed += v.norm();
    }
    if (speed > 1e-12) out.segment<2>(kDynTravelOffset) = (mean_v / speed).transpose();
  }
  return out;
}

}  // namespace toonstyle::eval
