// TrainFactors / TranslateFeatures (factor_training.h).
#include "core/style/factor_training.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/motion/dtw.h"
#include "core/motion/resample.h"
#include "core/factorization/sparse_coding.h"

namespace toonstyle::style {
namespace {

absl::Status CheckClips(const std::vector<FeatureClip>& clips, int num_characters,
                        int num_classes) {
  if (clips.empty()) return absl::InvalidArgumentError("no training clips");
  if (num_characters < 1 || num_classes < 1)
    return absl::InvalidArgumentError(absl::StrCat("need >= 1 character and class, got ",
                                                   num_characters, " and ", num_classes));
  std::vector<int> seen(num_characters, 0);
  const Eigen::Index d = clips[0].X.cols();
  for (size_t i = 0; i < clips.size(); ++i) {
    const FeatureClip& c = clips[i];
    if (c.X.rows() == 0 || c.X.cols() == 0)
      return absl::InvalidArgumentError(absl::StrCat("clip ", i, " has no frames"));
    if (c.X.cols() != d)
      return absl::InvalidArgumentError(
          absl::StrCat("clip ", i, " has ", c.X.cols(), " columns, clip 0 has ", d));
    if (c.character < 0 || c.character >= num_characters)
      return absl::InvalidArgumentError(absl::StrCat("clip ", i, ": character ", c.character,
                                                     " outside [0, ", num_characters, ")"));
    if (c.motion_class < 0 || c.motion_class >= num_classes)
      return absl::InvalidArgumentError(absl::StrCat("clip ", i, ": class ", c.motion_class,
                                                     " outside [0, ", num_classes, ")"));
    ++seen[c.character];
  }
  for (int c = 0; c < num_characters; ++c) {
    if (seen[c] == 0)
      return absl::InvalidArgumentError(absl::StrCat("character ", c, " has no clip"));
  }
  return absl::OkStatus();
}

// First row of each clip within its character's stacked matrix.
std::vector<Eigen::Index> ClipOffsets(const std::vector<FeatureClip>& clips,
                                      int num_characters) {
  std::vector<Eigen::Index> next(num_characters, 0), out(clips.size());
  for (size_t i = 0; i < clips.size(); ++i) {
    out[i] = next[clips[i].character];
    next[clips[i].character] += clips[i].X.rows();
  }
  return out;
}

}  // namespace

absl::StatusOr<Eigen::MatrixXi> BuildAlignedRows(const std::vector<FeatureClip>& clips,
                                                 int num_characters, int num_classes,
                                                 int stride) {
  if (absl::Status s = CheckClips(clips, num_characters, num_classes); !s.ok()) return s;
  if (stride < 1) return absl::InvalidArgumentError(absl::StrCat("stride must be >= 1, got ", stride));
  const std::vector<Eigen::Index> offsets = ClipOffsets(clips, num_characters);
  std::vector<int> per_character(num_characters, 0);
  for (const FeatureClip& c : clips) ++per_character[c.character];
  // by_cell[m][c] = clips of class m and character c, in input order.
  std::vector<std::vector<std::vector<int>>> by_cell(
      num_classes, std::vector<std::vector<int>>(num_characters));
  for (size_t i = 0; i < clips.size(); ++i)
    by_cell[clips[i].motion_class][clips[i].character].push_back(static_cast<int>(i));

  std::vector<Eigen::VectorXi> rows;
  for (int m = 0; m < num_classes; ++m) {
    int pivot = -1;
    for (int c = 0; c < num_characters; ++c) {
      if (by_cell[m][c].empty()) continue;
      if (pivot < 0 || per_character[c] > per_character[pivot]) pivot = c;
    }
    if (pivot < 0) continue;
    const std::vector<int>& pivots = by_cell[m][pivot];
    for (size_t p = 0; p < pivots.size(); ++p) {
      const FeatureClip& pc = clips[pivots[p]];
      const Eigen::Index n = pc.X.rows();
      // matched[c][i]: frame of character c's clip matched to pivot frame i.
      std::vector<std::vector<int>> matched(num_characters);
      for (int c = 0; c < num_characters; ++c) {
        if (c == pivot || by_cell[m][c].empty()) continue;
        const int q = by_cell[m][c][p % by_cell[m][c].size()];
        absl::StatusOr<motion::DtwResult> dtw = motion::Dtw(pc.X, clips[q].X);
        if (!dtw.ok())
          return absl::InvalidArgumentError(absl::StrCat("aligning clip ", q, " to clip ",
                                                         pivots[p], ": ",
                                                         dtw.status().message()));
        const auto pairs = motion::AlignedPairs(dtw->path);
        matched[c].resize(n);
        for (const auto& [i, j] : pairs) matched[c][i] = static_cast<int>(offsets[q] + j);
      }
      for (Eigen::Index i = 0; i < n; i += stride) {
        Eigen::VectorXi row = Eigen::VectorXi::Constant(num_characters, -1);
        row(pivot) = static_cast<int>(offsets[pivots[p]] + i);
        for (int c = 0; c < num_characters; ++c) {
          if (!matched[c].empty()) row(c) = matched[c][i];
        }
        rows.push_back(row);
      }
    }
  }
  Eigen::MatrixXi out(static_cast<Eigen::Index>(rows.size()), num_characters);
  for (size_t r = 0; r < rows.size(); ++r) out.row(static_cast<Eigen::Index>(r)) = rows[r].transpose();
  return out;
}

absl::StatusOr<TrainedFactors> TrainFactors(const std::vector<FeatureClip>& clips,
                                            int num_characters, int num_classes,
                                            const nnsf::NnsfOptions& options,
                                            const FeatureMap& map,
                                            const nnsf::ProgressCallback& cb) {
  std::string error;
  if (!options.IsValid(&error)) return absl::InvalidArgumentError(error);
  if (absl::Status s = CheckClips(clips, num_characters, num_classes); !s.ok()) return s;
  nnsf::NnsfData data;
  data.num_classes = num_classes;
  data.X.resize(num_characters);
  data.labels.resize(num_characters);
  std::vector<Eigen::Index> rows(num_characters, 0);
  for (const FeatureClip& c : clips) rows[c.character] += c.X.rows();
  const Eigen::Index d = clips[0].X.cols();
  for (int c = 0; c < num_characters; ++c) {
    data.X[c].resize(rows[c], d);
    data.labels[c].resize(rows[c]);
  }
  std::vector<Eigen::Index> next(num_characters, 0);
  for (const FeatureClip& c : clips) {
    data.X[c.character].middleRows(next[c.character], c.X.rows()) = c.X;
    data.labels[c.character].segment(next[c.character], c.X.rows()).setConstant(c.motion_class);
    next[c.character] += c.X.rows();
  }
  TrainedFactors out;
  if (options.mode == "aligned") {
    absl::StatusOr<Eigen::MatrixXi> a = BuildAlignedRows(clips, num_characters, num_classes,
                                                         options.align_stride);
    if (!a.ok()) return a.status();
    data.aligned = *std::move(a);
    out.aligned_rows = static_cast<int>(data.aligned.rows());
  }
  absl::StatusOr<nnsf::TrainSummary> s = nnsf::TrainNnsf(data, options, &out.factors, cb);
  if (!s.ok()) return s.status();
  out.summary = *std::move(s);
  double rss = 0;
  for (int c = 0; c < num_characters; ++c) {
    rss += (data.X[c] - out.factors.U[c] * out.factors.V[c]).squaredNorm();
    out.frames += data.X[c].rows();
  }
  out.reconstruction_rmse =
      std::sqrt(rss / static_cast<double>(std::max<int64_t>(1, out.frames * d)));
  out.labels = std::move(data.labels);
  out.stats = FitStyleStatistics(clips, map, num_characters, num_classes);
  out.stats.codes = FitCodeMoments(clips, out.factors.U, num_characters, num_classes);
  return out;
}

absl::StatusOr<TranslatedFeatures> TranslateFeatures(const nnsf::NnsfModel& model,
                                                     const StyleStatistics& stats,
                                                     const FeatureMap& map,
                                                     const nnsf::NnsfOptions& options,
                                                     const Eigen::MatrixXd& X_src, int src,
                                                     int tgt, double fps, int encode_iter) {
  if (!(fps > 0) || !std::isfinite(fps))
    return absl::InvalidArgumentError(absl::StrCat("fps must be positive, got ", fps));
  const int C = static_cast<int>(model.V.size());
  if (src < 0 || src >= C || tgt < 0 || tgt >= C)
    return absl::InvalidArgumentError(absl::StrCat("characters ", src, " -> ", tgt,
                                                   " outside [0, ", C, ")"));
  if (X_src.rows() == 0) return absl::InvalidArgumentError("source clip has no frames");
  if (X_src.cols() != model.V[src].cols())
    return absl::InvalidArgumentError(absl::StrCat("source clip has ", X_src.cols(),
                                                   " columns, the model ", model.V[src].cols()));
  nnsf::NnsfOptions o = options;
  if (encode_iter > 0) o.encode_iter = encode_iter;
  TranslatedFeatures out;
  // The "moments" and "angles" transfers need no codes: skip the encoding.
  if (options.transfer != "moments" && options.transfer != "angles") {
    absl::StatusOr<nnsf::Summary> e = nnsf::EncodeFixedV(X_src, model.V[src], o, &out.codes);
    if (!e.ok()) return e.status();
    out.encode_objective = e->final_objective;
    out.encode_iterations = e->iterations;
  }
  const Eigen::MatrixXd codes = motion::SmoothRows(out.codes, options.smooth_seconds * fps);
  if (options.transfer == "residual") {
    out.X = X_src + codes * (model.V[tgt] - model.V[src]);
  } else if (options.transfer == "code_moments") {
    const StyleMoments& cm = stats.codes;
    if (cm.mean.rows() != C || cm.mean.cols() != codes.cols())
      return absl::FailedPreconditionError(
          "transfer 'code_moments' needs the model's code moments (retrain: older models lack them)");
    // The residual form: the source keeps what its codes do not explain.
    out.X = X_src + TransferCodeMoments(codes, cm, src, tgt) * model.V[tgt] - codes * model.V[src];
  } else if (options.transfer == "angles") {
    const StyleMoments& a = stats.angles;
    if (a.mean.rows() != C || a.log_std.rows() != C || a.mean.cols() != kNumJoints ||
        a.log_std.cols() != kNumJoints)
      return absl::FailedPreconditionError(
          "transfer 'angles' needs the model's joint-angle moments (retrain: older models lack them)");
    const Eigen::MatrixXd moved = TransferAngles(FromFeatures(map, X_src), a, src, tgt);
    out.X = (moved.array() + map.offset) * map.scale;
  } else if (options.transfer == "moments" || options.transfer == "residual_moments") {
    const StyleMoments& moments = stats.moments;
    if (moments.mean.rows() != C || moments.log_std.rows() != C ||
        moments.mean.cols() != X_src.cols() || moments.log_std.cols() != X_src.cols())
      return absl::FailedPreconditionError(absl::StrCat(
          "transfer '", options.transfer,
          "' needs the model's style moments (retrain: older models lack them)"));
    out.X = TransferMoments(X_src, moments, src, tgt);
    if (options.transfer == "residual_moments") {
      // Plus what the style weights add beyond a change of mean and spread:
      // the residual delta of the codes with its own mean removed.
      Eigen::MatrixXd delta = codes * (model.V[tgt] - model.V[src]);
      delta.rowwise() -= delta.colwise().mean();
      out.X += delta;
    }
  } else {
    out.X = nnsf::TranslateCodes(codes, model.V[tgt]);
  }
  if (options.timing && stats.tempo.size() == C) {
    const double ratio = std::exp(stats.tempo(tgt) - stats.tempo(src));
    const int frames = std::max(
        1, static_cast<int>(std::lround(static_cast<double>(X_src.rows()) * ratio)));
    out.time_scale = static_cast<double>(frames) / static_cast<double>(X_src.rows());
    if (frames != X_src.rows()) out.X = motion::ResampleLinear(out.X, frames);
  }
  return out;
}

}  // namespace toonstyle::style
