// Per-character statistics and their transfers (style_statistics.h).
#include "core/style/style_statistics.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/skeleton/bones.h"

namespace toonstyle::style {
namespace {

// Unwraps each column over time (no jump of more than pi between frames).
Eigen::MatrixXd Unwrap(Eigen::MatrixXd a) {
  for (Eigen::Index t = 1; t < a.rows(); ++t) {
    for (Eigen::Index c = 0; c < a.cols(); ++c)
      a(t, c) = a(t - 1, c) + std::remainder(a(t, c) - a(t - 1, c), 2 * M_PI);
  }
  return a;
}

// The style moments of per-clip signals: values(i) is clip i's #frames by
// dim signal; its mean and log(std + floor) per column, fitted additively.
StyleMoments FitSignalMoments(const std::vector<FeatureClip>& clips,
                              const std::function<Eigen::MatrixXd(Eigen::Index)>& values, Eigen::Index dim,
                              double floor, int num_characters, int num_classes) {
  const Eigen::Index n = static_cast<Eigen::Index>(clips.size());
  Eigen::MatrixXd mean(n, dim), log_std(n, dim);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::MatrixXd x = values(i);
    const Eigen::RowVectorXd m = x.colwise().mean();
    mean.row(i) = m;
    const Eigen::RowVectorXd sd =
        ((x.rowwise() - m).colwise().squaredNorm() / std::max<double>(1.0, x.rows())).cwiseSqrt();
    log_std.row(i) = (sd.array() + floor).log().matrix();
  }
  StyleMoments out;
  out.mean = FitAdditive(clips, mean, num_characters, num_classes);
  out.log_std = FitAdditive(clips, log_std, num_characters, num_classes);
  return out;
}

}  // namespace

Eigen::MatrixXd FitAdditive(const std::vector<FeatureClip>& clips, const Eigen::MatrixXd& values,
                            int num_characters, int num_classes) {
  const Eigen::Index dim = values.cols();
  // Mean value of every observed cell.
  std::vector<Eigen::MatrixXd> cell(num_characters, Eigen::MatrixXd::Zero(num_classes, dim));
  Eigen::MatrixXd count = Eigen::MatrixXd::Zero(num_characters, num_classes);
  for (size_t i = 0; i < clips.size(); ++i) {
    const FeatureClip& c = clips[i];
    if (c.character < 0 || c.character >= num_characters || c.motion_class < 0 ||
        c.motion_class >= num_classes)
      continue;
    cell[c.character].row(c.motion_class) += values.row(static_cast<Eigen::Index>(i));
    count(c.character, c.motion_class) += 1;
  }
  for (int c = 0; c < num_characters; ++c) {
    for (int m = 0; m < num_classes; ++m) {
      if (count(c, m) > 0) cell[c].row(m) /= count(c, m);
    }
  }
  Eigen::MatrixXd tau = Eigen::MatrixXd::Zero(num_characters, dim);
  Eigen::MatrixXd mu = Eigen::MatrixXd::Zero(num_classes, dim);
  // Alternating least squares on the two-way additive model (converges
  // linearly; 200 sweeps are far more than tables of ~20 x 20 cells need).
  for (int sweep = 0; sweep < 200; ++sweep) {
    for (int m = 0; m < num_classes; ++m) {
      Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(dim);
      double n = 0;
      for (int c = 0; c < num_characters; ++c) {
        if (count(c, m) > 0) {
          sum += cell[c].row(m) - tau.row(c);
          n += 1;
        }
      }
      mu.row(m) = n > 0 ? Eigen::RowVectorXd(sum / n) : Eigen::RowVectorXd::Zero(dim);
    }
    for (int c = 0; c < num_characters; ++c) {
      Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(dim);
      double n = 0;
      for (int m = 0; m < num_classes; ++m) {
        if (count(c, m) > 0) {
          sum += cell[c].row(m) - mu.row(m);
          n += 1;
        }
      }
      tau.row(c) = n > 0 ? Eigen::RowVectorXd(sum / n) : Eigen::RowVectorXd::Zero(dim);
    }
  }
  // Only differences between characters are identified: centre them.
  tau.rowwise() -= tau.colwise().mean();
  return tau;
}

Eigen::VectorXd FitTempo(const std::vector<FeatureClip>& clips, int num_characters,
                         int num_classes) {
  Eigen::MatrixXd v(static_cast<Eigen::Index>(clips.size()), 1);
  for (size_t i = 0; i < clips.size(); ++i)
    v(static_cast<Eigen::Index>(i), 0) = std::log(std::max<double>(1.0, clips[i].X.rows()));
  return FitAdditive(clips, v, num_characters, num_classes).col(0);
}

StyleMoments FitMoments(const std::vector<FeatureClip>& clips, int num_characters,
                        int num_classes) {
  const Eigen::Index d = clips.empty() ? 0 : clips[0].X.cols();
  return FitSignalMoments(clips, [&](Eigen::Index i) { return clips[i].X; }, d, kMomentStdFloor, num_characters,
                          num_classes);
}

Eigen::MatrixXd TransferMoments(const Eigen::MatrixXd& X, const StyleMoments& m, int src, int tgt) {
  const Eigen::RowVectorXd mu = X.colwise().mean();
  const Eigen::RowVectorXd shift = m.mean.row(tgt) - m.mean.row(src);
  const Eigen::RowVectorXd scale =
      (m.log_std.row(tgt) - m.log_std.row(src)).array().min(kMaxLogScale).max(-kMaxLogScale).exp().matrix();
  Eigen::MatrixXd out = (X.rowwise() - mu).array().rowwise() * scale.array();
  out.rowwise() += mu + shift;
  return out;
}

StyleMoments FitAngleMoments(const std::vector<FeatureClip>& clips, const FeatureMap& map,
                             int num_characters, int num_classes) {
  const Eigen::Index n = static_cast<Eigen::Index>(clips.size());
  Eigen::MatrixXd mean(n, kNumJoints), log_std(n, kNumJoints);
  // Clip means are taken relative to a common reference per joint (the
  // circular mean over every clip's first frame), so that averaging means of
  // different clips never straddles the +-pi cut.
  Eigen::RowVectorXd c = Eigen::RowVectorXd::Zero(kNumJoints), s = c;
  std::vector<Eigen::MatrixXd> angles(clips.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    angles[i] = Unwrap(JointAngles(FromFeatures(map, clips[i].X)));
    c += angles[i].row(0).array().cos().matrix();
    s += angles[i].row(0).array().sin().matrix();
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::MatrixXd& a = angles[i];
    const Eigen::RowVectorXd m = a.colwise().mean();
    for (int j = 0; j < kNumJoints; ++j) {
      const double ref = std::atan2(s(j), c(j));
      mean(i, j) = ref + std::remainder(m(j) - ref, 2 * M_PI);
    }
    const Eigen::RowVectorXd sd =
        ((a.rowwise() - m).colwise().squaredNorm() / std::max<double>(1.0, a.rows())).cwiseSqrt();
    log_std.row(i) = (sd.array() + kAngleStdFloor).log().matrix();
  }
  StyleMoments out;
  out.mean = FitAdditive(clips, mean, num_characters, num_classes);
  out.log_std = FitAdditive(clips, log_std, num_characters, num_classes);
  return out;
}

Eigen::MatrixXd TransferAngles(const Eigen::MatrixXd& postures, const StyleMoments& m, int src, int tgt) {
  const Eigen::MatrixXd a = Unwrap(JointAngles(postures));
  const Eigen::RowVectorXd mu = a.colwise().mean();
  const Eigen::RowVectorXd shift = m.mean.row(tgt) - m.mean.row(src);
  const Eigen::RowVectorXd scale =
      (m.log_std.row(tgt) - m.log_std.row(src)).array().min(kMaxLogScale).max(-kMaxLogScale).exp().matrix();
  Eigen::MatrixXd moved = (a.rowwise() - mu).array().rowwise() * scale.array();
  moved.rowwise() += mu + shift;
  return PosturesFromJointAngles(moved, BoneLengths(postures));
}

StyleMoments FitCodeMoments(const std::vector<FeatureClip>& clips,
                            const std::vector<Eigen::MatrixXd>& codes, int num_characters,
                            int num_classes) {
  // Each clip's rows of its character's stacked codes, in input order.
  std::vector<Eigen::Index> first(clips.size());
  std::vector<Eigen::Index> next(static_cast<size_t>(num_characters), 0);
  for (size_t i = 0; i < clips.size(); ++i) {
    first[i] = next[clips[i].character];
    next[clips[i].character] += clips[i].X.rows();
  }
  const Eigen::Index k = codes.empty() ? 0 : codes[0].cols();
  return FitSignalMoments(
      clips,
      [&](Eigen::Index i) {
        return Eigen::MatrixXd(codes[clips[i].character].middleRows(first[i], clips[i].X.rows()));
      },
      k, kMomentStdFloor, num_characters, num_classes);
}

Eigen::MatrixXd TransferCodeMoments(const Eigen::MatrixXd& codes, const StyleMoments& m, int src, int tgt) {
  Eigen::MatrixXd u = TransferMoments(codes, m, src, tgt).cwiseMax(0.0);
  for (Eigen::Index t = 0; t < u.rows(); ++t) {
    const double norm = u.row(t).norm();
    if (norm > 0) u.row(t) /= norm;
  }
  return u;
}

StyleStatistics FitStyleStatistics(const std::vector<FeatureClip>& clips, const FeatureMap& map,
                                   int num_characters, int num_classes) {
  StyleStatistics out;
  out.tempo = FitTempo(clips, num_characters, num_classes);
  out.moments = FitMoments(clips, num_characters, num_classes);
  out.angles = FitAngleMoments(clips, map, num_characters, num_classes);
  return out;
}

}  // namespace toonstyle::style
