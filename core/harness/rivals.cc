#include "core/harness/rivals.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <utility>

#include <Eigen/Dense>

#include "absl/strings/str_format.h"
#include "core/motion/dtw.h"
#include "core/harness/method_base.h"
#include "core/motion/resample.h"

namespace toonstyle::harness {
namespace {

using internal::RivalBase;

class CopyMethod final : public RivalBase {
 public:
  std::string name() const override { return "copy"; }
  absl::Status Fit(const std::vector<LabeledClip>&, int, int) override {
    return absl::OkStatus();
  }
  absl::StatusOr<TranslatedClip> Translate(const LabeledClip& source,
                                            int target_style) const override {
    absl::Status s = CheckSource(source, target_style);
    if (!s.ok()) return s;
    return TranslatedClip{source.frames, {}};
  }
};

// Mean pose (1 by 34) of every style over all its training frames; styles
// without frames have count 0.
struct StyleMeans {
  Eigen::MatrixXd mean;        // num_styles by 34
  std::vector<int64_t> count;  // frames per style
};

StyleMeans ComputeStyleMeans(const std::vector<LabeledClip>& clips,
                             int num_styles) {
  StyleMeans m;
  m.mean = Eigen::MatrixXd::Zero(num_styles, kClipColumns);
  m.count.assign(num_styles, 0);
  for (const LabeledClip& c : clips) {
    m.mean.row(c.style) += c.frames.colwise().sum();
    m.count[c.style] += c.frames.rows();
  }
  for (int s = 0; s < num_styles; ++s) {
    if (m.count[s] > 0) m.mean.row(s) /= static_cast<double>(m.count[s]);
  }
  return m;
}

absl::Status CheckStyleSeen(const StyleMeans& m, int style, const char* role,
                            const std::string& method) {
  if (m.count[style] == 0) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "%s: %s style %d has no training frames", method, role, style));
  }
  return absl::OkStatus();
}

absl::StatusOr<TranslatedClip> ApplyMeanOffset(const StyleMeans& m,
                                               const LabeledClip& source,
                                               int target_style,
                                               const std::string& method) {
  absl::Status s = CheckStyleSeen(m, source.style, "source", method);
  if (s.ok()) s = CheckStyleSeen(m, target_style, "target", method);
  if (!s.ok()) return s;
  const Eigen::RowVectorXd offset =
      m.mean.row(target_style) - m.mean.row(source.style);
  return TranslatedClip{Eigen::MatrixXd(source.frames.rowwise() + offset), {}};
}

class MeanOffsetMethod final : public RivalBase {
 public:
  std::string name() const override { return "mean_offset"; }
  absl::Status Fit(const std::vector<LabeledClip>& clips, int num_styles, int) override {
    means_ = ComputeStyleMeans(clips, num_styles);
    return absl::OkStatus();
  }
  absl::StatusOr<TranslatedClip> Translate(const LabeledClip& source,
                                            int target_style) const override {
    absl::Status s = CheckSource(source, target_style);
    if (!s.ok()) return s;
    return ApplyMeanOffset(means_, source, target_style, name());
  }

 private:
  StyleMeans means_;
};

// x_t (row) = x_s (row) * m + b: m = A^T, 34 by 34; b 1 by 34.
struct AffineMap {
  Eigen::MatrixXd m;
  Eigen::RowVectorXd b;
  bool fallback = false;  // no shared content: mean offset instead
};

class AffineMethod final : public RivalBase {
 public:
  explicit AffineMethod(double ridge) : ridge_(ridge) {}
  std::string name() const override { return "affine"; }

  absl::Status CheckOptions() const override {
    if (!(ridge_ >= 0) || !std::isfinite(ridge_)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("affine: ridge must be finite and >= 0, got %g",
                          ridge_));
    }
    return absl::OkStatus();
  }
  absl::Status Fit(const std::vector<LabeledClip>& clips, int num_styles, int) override {
    clips_ = clips;
    means_ = ComputeStyleMeans(clips, num_styles);
    std::lock_guard<std::mutex> lock(mu_);
    maps_.clear();
    notes_.clear();
    return absl::OkStatus();
  }

  absl::StatusOr<TranslatedClip> Translate(const LabeledClip& source,
                                            int target_style) const override {
    absl::Status s = CheckSource(source, target_style);
    if (!s.ok()) return s;
    if (source.style == target_style) return TranslatedClip{source.frames, {}};
    absl::StatusOr<AffineMap> map = MapFor(source.style, target_style);
    if (!map.ok()) return map.status();
    if (map->fallback) {
      return ApplyMeanOffset(means_, source, target_style, name());
    }
    return TranslatedClip{Eigen::MatrixXd((source.frames * map->m).rowwise() + map->b), {}};
  }

  std::vector<std::string> notes() const override {
    std::lock_guard<std::mutex> lock(mu_);
    return notes_;
  }

 private:
  // The cached map, fitted on first use. Fitting under the lock serialises
  // concurrent first uses; later calls only copy the cached value.
  absl::StatusOr<AffineMap> MapFor(int from, int to) const {
    std::lock_guard<std::mutex> lock(mu_);
    const auto key = std::make_pair(from, to);
    auto it = maps_.find(key);
    if (it != maps_.end()) return it->second;
    absl::StatusOr<AffineMap> fit = Fit(from, to);
    if (!fit.ok()) return fit.status();
    maps_.emplace(key, *fit);
    return *fit;
  }

  // Ridge least squares on DTW-aligned pairs, centred so b is unpenalised:
  // min sum |(y - mu_t) - (x - mu_s) M|^2 + lambda |M - I|^2.
  absl::StatusOr<AffineMap> Fit(int from, int to) const {
    std::vector<Eigen::RowVectorXd> xs, ys;
    for (const LabeledClip& a : clips_) {
      if (a.style != from) continue;
      for (const LabeledClip& b : clips_) {
        if (b.style != to || b.content != a.content) continue;
        absl::StatusOr<motion::DtwResult> dtw = motion::Dtw(a.frames, b.frames);
        if (!dtw.ok()) return dtw.status();
        for (const auto& [i, j] : motion::AlignedPairs(dtw->path)) {
          xs.push_back(a.frames.row(i));
          ys.push_back(b.frames.row(j));
        }
      }
    }
    AffineMap map;
    if (xs.empty()) {
      map.fallback = true;
      notes_.push_back(absl::StrFormat(
          "affine %d->%d: the styles share no training content; used mean "
          "offset",
          from, to));
      return map;
    }
    const int n = static_cast<int>(xs.size());
    Eigen::MatrixXd x(n, kClipColumns), y(n, kClipColumns);
    for (int i = 0; i < n; ++i) {
      x.row(i) = xs[i];
      y.row(i) = ys[i];
    }
    const Eigen::RowVectorXd mu_s = x.colwise().mean();
    const Eigen::RowVectorXd mu_t = y.colwise().mean();
    x.rowwise() -= mu_s;
    y.rowwise() -= mu_t;
    const Eigen::MatrixXd cxx = x.transpose() * x;
    const double lambda = ridge_ * cxx.trace() / kClipColumns;
    const Eigen::MatrixXd eye =
        Eigen::MatrixXd::Identity(kClipColumns, kClipColumns);
    const Eigen::MatrixXd lhs = cxx + lambda * eye;
    const Eigen::MatrixXd rhs = x.transpose() * y + lambda * eye;
    map.m = lhs.completeOrthogonalDecomposition().solve(rhs);
    map.b = mu_t - mu_s * map.m;
    if (n < kClipColumns + 1) {
      notes_.push_back(absl::StrFormat(
          "affine %d->%d: only %d aligned frame pairs for 35 unknowns per "
          "coordinate; the map leans on the ridge",
          from, to, n));
    }
    return map;
  }

  double ridge_;
  std::vector<LabeledClip> clips_;
  StyleMeans means_;
  mutable std::mutex mu_;
  mutable std::map<std::pair<int, int>, AffineMap> maps_;
  mutable std::vector<std::string> notes_;
};

// Asymmetric bilinear model (Tenenbaum & Freeman 2000, eq. 2): y_sc = A_s b_c.
class BilinearMethod final : public RivalBase {
 public:
  BilinearMethod(int dim, int time_samples)
      : dim_(dim), time_samples_(time_samples) {}
  std::string name() const override { return "bilinear"; }

  absl::Status CheckOptions() const override {
    if (dim_ < 1 || time_samples_ < 2) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "bilinear: need dim >= 1 and time_samples >= 2, got %d and %d",
          dim_, time_samples_));
    }
    return absl::OkStatus();
  }
  absl::Status Fit(const std::vector<LabeledClip>& clips, int num_styles,
                   int num_contents) override {
    notes_.clear();
    FitModel(CellMeans(clips, num_styles, num_contents), num_styles,
             num_contents);
    return absl::OkStatus();
  }

  absl::StatusOr<TranslatedClip> Translate(const LabeledClip& source,
                                            int target_style) const override {
    absl::Status s = CheckSource(source, target_style);
    if (!s.ok()) return s;
    for (int style : {source.style, target_style}) {
      if (a_[style].size() == 0) {
        return absl::FailedPreconditionError(absl::StrFormat(
            "bilinear: style %d has no training clips", style));
      }
    }
    const Eigen::MatrixXd& a_src = a_[source.style];
    const Eigen::VectorXd y = Vectorize(source.frames);
    // b = argmin |y - A_src b|^2 + lambda |b|^2 (eq. 3 with the style known).
    const Eigen::MatrixXd gram =
        a_src.transpose() * a_src +
        RidgeFor(a_src) * Eigen::MatrixXd::Identity(j_, j_);
    const Eigen::VectorXd b = gram.ldlt().solve(a_src.transpose() * y);
    const Eigen::VectorXd out = a_[target_style] * b;
    const Eigen::MatrixXd sampled = Eigen::Map<const Eigen::MatrixXd>(
        out.data(), time_samples_, kClipColumns);
    return TranslatedClip{motion::ResampleLinear(sampled, static_cast<int>(source.frames.rows())), {}};
  }

  std::vector<std::string> notes() const override { return notes_; }

 private:
  static constexpr double kRidge = 1e-6;  // relative to the factor's scale
  static constexpr int kMaxSweeps = 300;
  // Stop when a sweep lowers the objective by less than this fraction.
  static constexpr double kTolerance = 1e-7;

  // Column-major T by 34 samples as one vector of length 34 T.
  Eigen::VectorXd Vectorize(const Eigen::MatrixXd& frames) const {
    const Eigen::MatrixXd r = motion::ResampleLinear(frames, time_samples_);
    return Eigen::Map<const Eigen::VectorXd>(r.data(), r.size());
  }

  // Ridge scaled by the mean squared column norm of a factor, so the fit
  // does not depend on how the scale is split between A and b.
  double RidgeFor(const Eigen::MatrixXd& factor) const {
    return kRidge * std::max(factor.squaredNorm() / factor.cols(), 1e-300);
  }

  // Mean vectorized clip of each (style, content) cell; empty if unseen.
  std::vector<std::vector<Eigen::VectorXd>> CellMeans(
      const std::vector<LabeledClip>& clips, int num_styles,
      int num_contents) const {
    std::vector<std::vector<Eigen::VectorXd>> y(
        num_styles, std::vector<Eigen::VectorXd>(num_contents));
    std::vector<std::vector<int>> count(num_styles,
                                        std::vector<int>(num_contents, 0));
    for (const LabeledClip& c : clips) {
      Eigen::VectorXd v = Vectorize(c.frames);
      Eigen::VectorXd& cell = y[c.style][c.content];
      if (cell.size() == 0) cell = Eigen::VectorXd::Zero(v.size());
      cell += v;
      ++count[c.style][c.content];
    }
    for (int s = 0; s < num_styles; ++s) {
      for (int c = 0; c < num_contents; ++c) {
        if (count[s][c] > 0) y[s][c] /= count[s][c];
      }
    }
    return y;
  }

  void FitModel(const std::vector<std::vector<Eigen::VectorXd>>& y,
                int num_styles, int num_contents) {
    const int d = time_samples_ * kClipColumns;
    std::vector<int> styles, contents;
    for (int s = 0; s < num_styles; ++s) {
      bool any = false;
      for (int c = 0; c < num_contents; ++c) any |= y[s][c].size() > 0;
      if (any) styles.push_back(s);
    }
    for (int c = 0; c < num_contents; ++c) {
      bool any = false;
      for (int s = 0; s < num_styles; ++s) any |= y[s][c].size() > 0;
      if (any) contents.push_back(c);
    }
    const int ns = static_cast<int>(styles.size());
    const int nc = static_cast<int>(contents.size());
    j_ = std::min(dim_, nc);
    if (j_ < dim_) {
      notes_.push_back(absl::StrFormat(
          "bilinear: dim %d capped at %d, the number of contents seen", dim_,
          j_));
    }
    // Mean-filled matrix (ns d by nc): a missing cell takes its style's mean.
    Eigen::MatrixXd m(static_cast<Eigen::Index>(ns) * d, nc);
    for (int si = 0; si < ns; ++si) {
      Eigen::VectorXd mean = Eigen::VectorXd::Zero(d);
      int seen = 0;
      for (int ci = 0; ci < nc; ++ci) {
        if (y[styles[si]][contents[ci]].size() == 0) continue;
        mean += y[styles[si]][contents[ci]];
        ++seen;
      }
      mean /= seen;
      for (int ci = 0; ci < nc; ++ci) {
        const Eigen::VectorXd& cell = y[styles[si]][contents[ci]];
        m.block(static_cast<Eigen::Index>(si) * d, ci, d, 1) =
            cell.size() > 0 ? cell : mean;
      }
    }
    // Leading right singular vectors from the small nc by nc Gram matrix.
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m.transpose() * m);
    Eigen::MatrixXd b = eig.eigenvectors().rightCols(j_).transpose();  // j nc
    Eigen::MatrixXd a_all = m * b.transpose();                         // ns d j
    std::vector<Eigen::MatrixXd> a(ns);
    for (int si = 0; si < ns; ++si) {
      a[si] = a_all.middleRows(static_cast<Eigen::Index>(si) * d, d);
    }
    // Observed cells of each style side by side (d by #contents seen), so
    // both half-steps are a few matrix products per style.
    std::vector<Eigen::MatrixXd> ys(ns);
    std::vector<std::vector<int>> seen(ns);
    double y_norm2 = 0;
    for (int si = 0; si < ns; ++si) {
      for (int ci = 0; ci < nc; ++ci) {
        if (y[styles[si]][contents[ci]].size() > 0) seen[si].push_back(ci);
      }
      ys[si].resize(d, static_cast<Eigen::Index>(seen[si].size()));
      for (size_t k = 0; k < seen[si].size(); ++k) {
        ys[si].col(k) = y[styles[si]][contents[seen[si][k]]];
      }
      y_norm2 += ys[si].squaredNorm();
    }
    const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(j_, j_);
    double previous = -1, objective = 0;
    int sweep = 0;
    for (; sweep < kMaxSweeps; ++sweep) {
      // A step (ridge least squares per style over its contents):
      // A_s = Y_s B_s^T (B_s B_s^T + lambda I)^-1.
      const double ridge_a = RidgeFor(b);
      for (int si = 0; si < ns; ++si) {
        Eigen::MatrixXd bs(j_, ys[si].cols());
        for (size_t k = 0; k < seen[si].size(); ++k) {
          bs.col(k) = b.col(seen[si][k]);
        }
        const Eigen::MatrixXd bb = bs * bs.transpose() + ridge_a * eye;
        a[si] = bb.ldlt().solve(bs * ys[si].transpose()).transpose();
      }
      // b step per content over the styles that show it:
      // (sum_s A_s^T A_s + lambda I) b_c = sum_s A_s^T y_sc.
      double ridge_b = 0;
      std::vector<Eigen::MatrixXd> ata(ns), aty(ns);
      for (int si = 0; si < ns; ++si) {
        ridge_b += RidgeFor(a[si]) / ns;
        ata[si] = a[si].transpose() * a[si];
        aty[si] = a[si].transpose() * ys[si];
      }
      std::vector<Eigen::MatrixXd> lhs(nc, ridge_b * eye);
      Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(j_, nc);
      for (int si = 0; si < ns; ++si) {
        for (size_t k = 0; k < seen[si].size(); ++k) {
          lhs[seen[si][k]] += ata[si];
          rhs.col(seen[si][k]) += aty[si].col(k);
        }
      }
      for (int ci = 0; ci < nc; ++ci) b.col(ci) = lhs[ci].ldlt().solve(rhs.col(ci));
      // |Y - A B|^2 over observed cells from the normal-equation pieces.
      objective = y_norm2;
      for (int si = 0; si < ns; ++si) {
        for (size_t k = 0; k < seen[si].size(); ++k) {
          const auto bc = b.col(seen[si][k]);
          objective += bc.dot(ata[si] * bc) - 2 * bc.dot(aty[si].col(k));
        }
      }
      if (previous >= 0 && previous - objective <= kTolerance * previous) {
        break;
      }
      previous = objective;
    }
    notes_.push_back(absl::StrFormat(
        "bilinear: %d ALS sweeps, relative residual %.3g of the training "
        "cells",
        sweep, std::sqrt(std::max(objective, 0.0) / std::max(y_norm2, 1e-300))));
    a_.assign(num_styles, Eigen::MatrixXd());
    for (int si = 0; si < ns; ++si) a_[styles[si]] = std::move(a[si]);
  }

  int dim_;
  int time_samples_;
  int j_ = 0;
  std::vector<Eigen::MatrixXd> a_;  // per style: 34 T by j, empty if unseen
  std::vector<std::string> notes_;
};

}  // namespace

std::unique_ptr<TranslationMethod> MakeCopy() {
  return std::make_unique<CopyMethod>();
}
std::unique_ptr<TranslationMethod> MakeMeanOffset() {
  return std::make_unique<MeanOffsetMethod>();
}
std::unique_ptr<TranslationMethod> MakeAffine(double ridge) {
  return std::make_unique<AffineMethod>(ridge);
}
std::unique_ptr<TranslationMethod> MakeBilinear(int dim, int time_samples) {
  return std::make_unique<BilinearMethod>(dim, time_samples);
}

absl::Status ValidateLabeledClip(const LabeledClip& clip, int num_styles,
                                 int num_contents, const std::string& what) {
  const Eigen::MatrixXd& f = clip.frames;
  if (f.rows() == 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s has no frames", what));
  }
  if (f.cols() != kClipColumns) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s has %d columns; expected %d (17 key points, x and y)", what,
        f.cols(), kClipColumns));
  }
  if (clip.style < 0 || clip.style >= num_styles) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s: style %d out of range [0, %d)", what, clip.style, num_styles));
  }
  if (clip.content < 0 || clip.content >= num_contents) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s: content %d out of range [0, %d)", what,
                        clip.content, num_contents));
  }
  if (!(clip.fps > 0) || !std::isfinite(clip.fps)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s: fps %g must be finite and > 0", what, clip.fps));
  }
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    for (Eigen::Index c = 0; c < f.cols(); ++c) {
      if (!std::isfinite(f(i, c))) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: frame %d column %d (joint %d %s) is not finite", what, i, c,
            c / 2, c % 2 == 0 ? "x" : "y"));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace toonstyle::harness
