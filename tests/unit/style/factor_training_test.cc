// Tests of core/style/factor_training.h on small synthetic problems with known
// answers: the tempo model, the DTW-aligned rows of mode "aligned", training,
// feature translation (transfer, timing, smoothing) and the time smoother.
#include "core/style/factor_training.h"
#include "core/motion/resample.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace toonstyle::style {
namespace {

// The statistics a translation reads, from a tempo and feature moments.
StyleStatistics Stats(const Eigen::VectorXd& tempo, const StyleMoments& moments) {
  StyleStatistics s;
  s.tempo = tempo;
  s.moments = moments;
  return s;
}

using ::testing::HasSubstr;

Eigen::MatrixXd RandomNonNegative(Eigen::Index rows, Eigen::Index cols, uint64_t seed,
                                  double lo = 0.0, double hi = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dist(lo, hi);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = dist(rng);
  return m;
}

// A clip of `frames` frames (2 columns, content irrelevant to the tempo).
FeatureClip Clip(int frames, int character, int motion_class) {
  return {Eigen::MatrixXd::Constant(frames, 2, 0.5), character, motion_class};
}

Eigen::VectorXd Centered(Eigen::VectorXd v) {
  v.array() -= v.mean();
  return v;
}

// Durations a_c * b_m, so log duration = log a_c + log b_m exactly.
constexpr int kCharacterFactor[3] = {1, 2, 3};
constexpr int kClassFactor[3] = {10, 20, 15};

Eigen::VectorXd PlantedTau() {
  Eigen::VectorXd tau(3);
  for (int c = 0; c < 3; ++c) tau(c) = std::log(static_cast<double>(kCharacterFactor[c]));
  return Centered(tau);
}

TEST(FitTempo, RecoversPlantedOffsetsOnACompleteTable) {
  std::vector<FeatureClip> clips;
  for (int c = 0; c < 3; ++c) {
    for (int m = 0; m < 3; ++m) clips.push_back(Clip(kCharacterFactor[c] * kClassFactor[m], c, m));
  }
  clips.push_back(Clip(kCharacterFactor[1] * kClassFactor[2], 1, 2));  // a repeated cell
  const Eigen::VectorXd tau = FitTempo(clips, 3, 3);
  ASSERT_EQ(tau.size(), 3);
  EXPECT_NEAR(tau.sum(), 0.0, 1e-12);
  EXPECT_LT((tau - PlantedTau()).norm(), 1e-9) << tau.transpose();
}

TEST(FitTempo, RecoversPlantedOffsetsWithAMissingCell) {
  std::vector<FeatureClip> clips;
  for (int c = 0; c < 3; ++c) {
    for (int m = 0; m < 3; ++m) {
      if (c == 2 && m == 0) continue;  // character 2 never shows class 0
      clips.push_back(Clip(kCharacterFactor[c] * kClassFactor[m], c, m));
    }
  }
  const Eigen::VectorXd tau = FitTempo(clips, 3, 3);
  ASSERT_EQ(tau.size(), 3);
  EXPECT_NEAR(tau.sum(), 0.0, 1e-12);
  EXPECT_LT((tau - PlantedTau()).norm(), 1e-6) << tau.transpose();
}

TEST(FitTempo, TwoCharactersOneClassGiveTheirLogRatio) {
  const std::vector<FeatureClip> clips = {Clip(30, 0, 0), Clip(60, 1, 0)};
  const Eigen::VectorXd tau = FitTempo(clips, 2, 1);
  ASSERT_EQ(tau.size(), 2);
  EXPECT_NEAR(tau(1) - tau(0), std::log(2.0), 1e-12);
  EXPECT_NEAR(tau.sum(), 0.0, 1e-12);
}

// A smooth, strictly monotone (in its first column) path through feature
// space sampled at `frames` instants of [0, 1]: clips of it at different
// lengths are resamplings of one another.
Eigen::MatrixXd Path(int frames) {
  Eigen::MatrixXd x(frames, 4);
  for (int i = 0; i < frames; ++i) {
    const double s = frames == 1 ? 0.0 : static_cast<double>(i) / (frames - 1);
    x(i, 0) = 2.0 * s;
    x(i, 1) = 1.0 + std::sin(3.0 * s);
    x(i, 2) = s * s;
    x(i, 3) = 0.5 + 0.4 * std::cos(5.0 * s);
  }
  return x;
}

TEST(BuildAlignedRows, ClipResampledToTwiceTheLengthMapsFrameIToAbout2I) {
  const int n = 20;
  const std::vector<FeatureClip> clips = {{Path(n), 0, 0}, {Path(2 * n), 1, 0}};
  absl::StatusOr<Eigen::MatrixXi> rows = BuildAlignedRows(clips, 2, 1, 1);
  ASSERT_TRUE(rows.ok()) << rows.status();
  // Equal clip counts: the pivot is the lower index, character 0.
  ASSERT_EQ(rows->rows(), n);
  ASSERT_EQ(rows->cols(), 2);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ((*rows)(i, 0), i);
    EXPECT_NEAR((*rows)(i, 1), 2 * i, 2.0) << "pivot frame " << i;
    EXPECT_GE((*rows)(i, 1), 0);
    EXPECT_LT((*rows)(i, 1), 2 * n);
    if (i > 0) {
      EXPECT_GT((*rows)(i, 1), (*rows)(i - 1, 1)) << "pivot frame " << i;
    }
  }
  EXPECT_EQ((*rows)(0, 1), 0);
  EXPECT_GE((*rows)(n - 1, 1), 2 * n - 3);
}

TEST(BuildAlignedRows, StrideKeepsEveryStrideThPivotFrame) {
  const int n = 20;
  const std::vector<FeatureClip> clips = {{Path(n), 0, 0}, {Path(2 * n), 1, 0}};
  absl::StatusOr<Eigen::MatrixXi> all = BuildAlignedRows(clips, 2, 1, 1);
  ASSERT_TRUE(all.ok()) << all.status();
  for (int stride : {2, 3, 7}) {
    absl::StatusOr<Eigen::MatrixXi> rows = BuildAlignedRows(clips, 2, 1, stride);
    ASSERT_TRUE(rows.ok()) << rows.status();
    ASSERT_EQ(rows->rows(), (n + stride - 1) / stride) << "stride " << stride;
    for (Eigen::Index r = 0; r < rows->rows(); ++r) {
      EXPECT_EQ((*rows)(r, 0), stride * r);
      EXPECT_EQ((*rows)(r, 1), (*all)(stride * r, 1));
    }
  }
  EXPECT_FALSE(BuildAlignedRows(clips, 2, 1, 0).ok());
}

TEST(BuildAlignedRows, PivotIsTheCharacterWithMostClipsAndIndicesAreStacked) {
  const int n = 20;
  // Input order: character 1's class-1 clip comes first, so its class-0 clip
  // starts at frame 10 of character 1's stacked frames.
  const std::vector<FeatureClip> clips = {
      {Path(10), 1, 1}, {Path(n), 0, 0}, {Path(2 * n), 1, 0}};
  absl::StatusOr<Eigen::MatrixXi> rows = BuildAlignedRows(clips, 2, 2, 1);
  ASSERT_TRUE(rows.ok()) << rows.status();
  // Class 0: pivot character 1 (two clips), 40 rows; class 1: 10 rows.
  ASSERT_EQ(rows->rows(), 2 * n + 10);
  for (int i = 0; i < 2 * n; ++i) {
    EXPECT_EQ((*rows)(i, 1), 10 + i);
    EXPECT_NEAR((*rows)(i, 0), i / 2.0, 1.5) << "pivot frame " << i;
    if (i > 0) {
      EXPECT_GE((*rows)(i, 0), (*rows)(i - 1, 0));
    }
  }
  EXPECT_EQ((*rows)(0, 0), 0);
  EXPECT_EQ((*rows)(2 * n - 1, 0), n - 1);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ((*rows)(2 * n + i, 1), i);
    EXPECT_EQ((*rows)(2 * n + i, 0), -1);  // character 0 has no class-1 clip
  }
}

TEST(BuildAlignedRows, RejectsBadClips) {
  std::vector<FeatureClip> clips = {{Path(10), 0, 0}, {Path(12), 1, 0}};
  EXPECT_TRUE(BuildAlignedRows(clips, 2, 1).ok());
  EXPECT_THAT(BuildAlignedRows(clips, 3, 1).status().message(), HasSubstr("character 2 has no clip"));
  clips[1].motion_class = 1;
  EXPECT_THAT(BuildAlignedRows(clips, 2, 1).status().message(), HasSubstr("clip 1: class 1"));
  clips[1].motion_class = 0;
  clips[1].X = Eigen::MatrixXd(0, 4);
  EXPECT_THAT(BuildAlignedRows(clips, 2, 1).status().message(), HasSubstr("clip 1 has no frames"));
  EXPECT_FALSE(BuildAlignedRows({}, 2, 1).ok());
}

// Two characters, two classes, paths of different speeds.
std::vector<FeatureClip> TwoByTwoClips() {
  std::vector<FeatureClip> clips;
  for (int c = 0; c < 2; ++c) {
    for (int m = 0; m < 2; ++m) {
      Eigen::MatrixXd x = Path((c + 1) * 16 + 4 * m);
      x.col(1 + m) *= 1.0 + 0.5 * c;  // the character's style
      clips.push_back({x, c, m});
    }
  }
  return clips;
}

nnsf::NnsfOptions FastOptions(const std::string& mode) {
  nnsf::NnsfOptions o;
  o.mode = mode;
  o.rank = 4;
  o.max_iter = 60;
  o.pooled_iter = 60;
  o.encode_iter = 60;
  o.align_stride = 1;
  return o;
}

TEST(TrainFactors, TrainsEveryModeWithShapesTempoAndAlignedRows) {
  const std::vector<FeatureClip> clips = TwoByTwoClips();
  for (const char* mode : nnsf::kModes) {
    absl::StatusOr<TrainedFactors> t = TrainFactors(clips, 2, 2, FastOptions(mode));
    ASSERT_TRUE(t.ok()) << mode << ": " << t.status();
    ASSERT_EQ(t->factors.U.size(), 2u) << mode;
    ASSERT_EQ(t->labels.size(), 2u) << mode;
    for (int c = 0; c < 2; ++c) {
      const int frames = (c + 1) * 16 + (c + 1) * 16 + 4;
      EXPECT_EQ(t->factors.U[c].rows(), frames) << mode;
      EXPECT_EQ(t->factors.V[c].rows(), 4) << mode;
      EXPECT_EQ(t->factors.V[c].cols(), 4) << mode;
      ASSERT_EQ(t->labels[c].size(), frames) << mode;
      EXPECT_EQ(t->labels[c]((c + 1) * 16 - 1), 0) << mode;  // last frame of the class-0 clip
      EXPECT_EQ(t->labels[c]((c + 1) * 16), 1) << mode;      // first of the class-1 clip
    }
    ASSERT_EQ(t->stats.tempo.size(), 2) << mode;
    EXPECT_NEAR(t->stats.tempo.sum(), 0.0, 1e-12) << mode;
    EXPECT_GT(t->stats.tempo(1), t->stats.tempo(0)) << mode;  // character 1 is slower
    EXPECT_TRUE(std::isfinite(t->summary.objective)) << mode;
    if (std::string(mode) == "aligned") {
      // Pivot character 0 (tie): one row per frame of its two clips.
      EXPECT_EQ(t->aligned_rows, 16 + 20) << mode;
    } else {
      EXPECT_EQ(t->aligned_rows, 0) << mode;
    }
  }
}

TEST(TrainFactors, RejectsBadInput) {
  std::vector<FeatureClip> clips = TwoByTwoClips();
  nnsf::NnsfOptions o = FastOptions("paper");
  EXPECT_THAT(TrainFactors(clips, 3, 2, o).status().message(), HasSubstr("character 2 has no clip"));
  o.mode = "bogus";
  EXPECT_EQ(TrainFactors(clips, 2, 2, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = FastOptions("paper");
  clips[2].X(3, 1) = -1.0;
  EXPECT_EQ(TrainFactors(clips, 2, 2, o).status().code(), absl::StatusCode::kInvalidArgument);
  clips = TwoByTwoClips();
  clips[3].X = Eigen::MatrixXd::Constant(5, 3, 1.0);
  EXPECT_THAT(TrainFactors(clips, 2, 2, o).status().message(), HasSubstr("clip 3 has 3 columns"));
}

const StyleMoments kNoMoments;  // transfers other than the moment ones ignore it

// A hand-made two-character model: k = 3 components over d = 6 features.
struct HandModel {
  nnsf::NnsfModel model;
  Eigen::MatrixXd X_src;  // character 0's clip, planted as U0 V_0
};

HandModel MakeHandModel(int frames = 24) {
  HandModel h;
  h.model.V = {RandomNonNegative(3, 6, 61, 0.2, 1.0), RandomNonNegative(3, 6, 62, 0.2, 1.0)};
  Eigen::MatrixXd u = RandomNonNegative(frames, 3, 63);
  u.rowwise().normalize();
  h.X_src = u * h.model.V[0];
  return h;
}

nnsf::NnsfOptions TranslateOptions() {
  nnsf::NnsfOptions o;
  o.rank = 3;
  o.encode_iter = 100;
  return o;
}

TEST(TranslateFeatures, ResidualTransferToTheSameCharacterReturnsTheSourceExactly) {
  const HandModel h = MakeHandModel();
  nnsf::NnsfOptions o = TranslateOptions();
  o.transfer = "residual";
  for (int c = 0; c < 2; ++c) {
    absl::StatusOr<TranslatedFeatures> t =
        TranslateFeatures(h.model, Stats(Eigen::VectorXd::Zero(2), kNoMoments), {}, o, h.X_src, c, c, 30.0);
    ASSERT_TRUE(t.ok()) << t.status();
    EXPECT_TRUE(t->X == h.X_src) << "character " << c;
    EXPECT_EQ(t->time_scale, 1.0);
  }
}

TEST(TranslateFeatures, CodesTransferIsSourceCodesTimesTargetWeights) {
  const HandModel h = MakeHandModel();
  const nnsf::NnsfOptions o = TranslateOptions();
  absl::StatusOr<TranslatedFeatures> t =
      TranslateFeatures(h.model, Stats(Eigen::VectorXd::Zero(2), kNoMoments), {}, o, h.X_src, 0, 1, 30.0);
  ASSERT_TRUE(t.ok()) << t.status();
  ASSERT_EQ(t->codes.rows(), h.X_src.rows());
  ASSERT_EQ(t->codes.cols(), 3);
  ASSERT_EQ(t->X.rows(), h.X_src.rows());
  ASSERT_EQ(t->X.cols(), 6);
  EXPECT_LT((t->X - t->codes * h.model.V[1]).norm(), 1e-12 * (1 + t->X.norm()));
  EXPECT_EQ(t->time_scale, 1.0);
  EXPECT_GT(t->encode_iterations, 0);
  EXPECT_TRUE(std::isfinite(t->encode_objective));
  // The source is planted in V_0's span: its codes reconstruct it.
  EXPECT_LT((t->codes * h.model.V[0] - h.X_src).norm() / h.X_src.norm(), 0.2);
  // Residual transfer to another character: X_src + U (V_1 - V_0).
  nnsf::NnsfOptions r = o;
  r.transfer = "residual";
  absl::StatusOr<TranslatedFeatures> res =
      TranslateFeatures(h.model, Stats(Eigen::VectorXd::Zero(2), kNoMoments), {}, r, h.X_src, 0, 1, 30.0);
  ASSERT_TRUE(res.ok()) << res.status();
  EXPECT_LT((res->X - (h.X_src + res->codes * (h.model.V[1] - h.model.V[0]))).norm(), 1e-12);
  // encode_iter overrides the options' value.
  absl::StatusOr<TranslatedFeatures> few =
      TranslateFeatures(h.model, Stats(Eigen::VectorXd::Zero(2), kNoMoments), {}, o, h.X_src, 0, 1, 30.0, 3);
  ASSERT_TRUE(few.ok()) << few.status();
  EXPECT_LE(few->encode_iterations, 3);
}

TEST(TranslateFeatures, TimingResamplesByTheTempoRatio) {
  const HandModel h = MakeHandModel(24);
  nnsf::NnsfOptions o = TranslateOptions();
  o.timing = true;
  Eigen::VectorXd tempo(2);
  tempo << 0.0, std::log(2.0);
  absl::StatusOr<TranslatedFeatures> slow = TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, o, h.X_src, 0, 1, 30.0);
  ASSERT_TRUE(slow.ok()) << slow.status();
  EXPECT_EQ(slow->X.rows(), 48);
  EXPECT_EQ(slow->X.cols(), 6);
  EXPECT_EQ(slow->codes.rows(), 24);
  EXPECT_DOUBLE_EQ(slow->time_scale, 2.0);
  // The resampled clip starts and ends where the untimed translation does.
  nnsf::NnsfOptions untimed = o;
  untimed.timing = false;
  absl::StatusOr<TranslatedFeatures> plain =
      TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, untimed, h.X_src, 0, 1, 30.0);
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_EQ(plain->X.rows(), 24);
  EXPECT_LT((slow->X.row(0) - plain->X.row(0)).norm(), 1e-12);
  EXPECT_LT((slow->X.row(47) - plain->X.row(23)).norm(), 1e-12);

  absl::StatusOr<TranslatedFeatures> fast = TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, o, h.X_src, 1, 0, 30.0);
  ASSERT_TRUE(fast.ok()) << fast.status();
  EXPECT_EQ(fast->X.rows(), 12);
  EXPECT_DOUBLE_EQ(fast->time_scale, 0.5);
  absl::StatusOr<TranslatedFeatures> same = TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, o, h.X_src, 1, 1, 30.0);
  ASSERT_TRUE(same.ok()) << same.status();
  EXPECT_EQ(same->X.rows(), 24);
  // A tempo vector of the wrong size turns timing off.
  absl::StatusOr<TranslatedFeatures> no_tempo =
      TranslateFeatures(h.model, Stats(Eigen::VectorXd(), kNoMoments), {}, o, h.X_src, 0, 1, 30.0);
  ASSERT_TRUE(no_tempo.ok()) << no_tempo.status();
  EXPECT_EQ(no_tempo->X.rows(), 24);
}

TEST(TranslateFeatures, SmoothingDecodesSmoothedCodes) {
  const HandModel h = MakeHandModel(30);
  nnsf::NnsfOptions o = TranslateOptions();
  o.smooth_seconds = 0.1;  // 3 frames at 30 fps
  absl::StatusOr<TranslatedFeatures> t =
      TranslateFeatures(h.model, Stats(Eigen::VectorXd::Zero(2), kNoMoments), {}, o, h.X_src, 0, 1, 30.0);
  ASSERT_TRUE(t.ok()) << t.status();
  const Eigen::MatrixXd want = motion::SmoothRows(t->codes, 3.0) * h.model.V[1];
  EXPECT_LT((t->X - want).norm(), 1e-12 * (1 + want.norm()));
  EXPECT_GT((t->X - t->codes * h.model.V[1]).norm(), 1e-6);  // smoothing did something
}

TEST(TranslateFeatures, RejectsBadArguments) {
  const HandModel h = MakeHandModel();
  const nnsf::NnsfOptions o = TranslateOptions();
  const Eigen::VectorXd tempo = Eigen::VectorXd::Zero(2);
  for (double fps : {0.0, -30.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    absl::StatusOr<TranslatedFeatures> t = TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, o, h.X_src, 0, 1, fps);
    EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument) << "fps " << fps;
    EXPECT_THAT(t.status().message(), HasSubstr("fps"));
  }
  EXPECT_FALSE(TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, o, h.X_src, 0, 2, 30.0).ok());
  EXPECT_FALSE(TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, o, h.X_src, -1, 0, 30.0).ok());
  EXPECT_FALSE(TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, o, Eigen::MatrixXd(0, 6), 0, 1, 30.0).ok());
  EXPECT_THAT(TranslateFeatures(h.model, Stats(tempo, kNoMoments), {}, o, h.X_src.leftCols(5), 0, 1, 30.0).status().message(),
              HasSubstr("columns"));
}

// Character 1's clips are character 0's with every feature's deviation from
// the clip mean doubled and the mean raised by 0.5 (per class).
std::vector<FeatureClip> MomentClips() {
  std::vector<FeatureClip> clips;
  for (int m = 0; m < 2; ++m) {
    Eigen::MatrixXd x = Path(20 + 5 * m);
    x.col(0) *= 1.0 + m;  // classes differ too
    const Eigen::RowVectorXd mu = x.colwise().mean();
    Eigen::MatrixXd y = (2.0 * (x.rowwise() - mu)).rowwise() + (mu.array() + 0.5).matrix();
    clips.push_back({x, 0, m});
    clips.push_back({y, 1, m});
  }
  return clips;
}

TEST(FitMoments, RecoversPlantedMeanAndSpreadOffsets) {
  const StyleMoments m = FitMoments(MomentClips(), 2, 2);
  ASSERT_EQ(m.mean.rows(), 2);
  ASSERT_EQ(m.mean.cols(), 4);
  ASSERT_EQ(m.log_std.rows(), 2);
  ASSERT_EQ(m.log_std.cols(), 4);
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(m.mean(1, j) - m.mean(0, j), 0.5, 1e-9) << j;
    EXPECT_NEAR(m.mean(0, j) + m.mean(1, j), 0.0, 1e-12) << j;  // centred
    // log(2 sd + floor) - log(sd + floor), sd >= 0.1 here: about log 2.
    EXPECT_NEAR(m.log_std(1, j) - m.log_std(0, j), std::log(2.0), 0.02) << j;
  }
}

TEST(TranslateFeatures, MomentsTransferMovesMeanAndSpread) {
  const std::vector<FeatureClip> clips = MomentClips();
  const StyleMoments moments = FitMoments(clips, 2, 2);
  // The moment transfer maps character 0's clip onto character 1's.
  const Eigen::MatrixXd moved = TransferMoments(clips[0].X, moments, 0, 1);
  EXPECT_LT((moved - clips[1].X).cwiseAbs().maxCoeff(), 0.02);
  EXPECT_LT((TransferMoments(clips[0].X, moments, 1, 1) - clips[0].X).cwiseAbs().maxCoeff(), 1e-12);
  // Through TranslateFeatures (any model with two characters of width 4).
  nnsf::NnsfModel model;
  model.V = {RandomNonNegative(3, 4, 81, 0.2, 1.0), RandomNonNegative(3, 4, 82, 0.2, 1.0)};
  nnsf::NnsfOptions o = TranslateOptions();
  o.transfer = "moments";
  absl::StatusOr<TranslatedFeatures> t =
      TranslateFeatures(model, Stats(Eigen::VectorXd::Zero(2), moments), {}, o, clips[0].X, 0, 1, 30.0);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_LT((t->X - moved).norm(), 1e-12);
  // It needs no codes, so none are computed.
  EXPECT_EQ(t->codes.size(), 0);
  EXPECT_EQ(t->encode_iterations, 0);
  // Without moments the moment transfers cannot run.
  for (const char* transfer : {"moments", "residual_moments"}) {
    o.transfer = transfer;
    EXPECT_EQ(TranslateFeatures(model, Stats(Eigen::VectorXd::Zero(2), kNoMoments), {}, o, clips[0].X, 0, 1,
                                30.0)
                  .status()
                  .code(),
              absl::StatusCode::kFailedPrecondition)
        << transfer;
  }
  // residual_moments = moments + the mean-free residual delta.
  o.transfer = "residual_moments";
  absl::StatusOr<TranslatedFeatures> rm =
      TranslateFeatures(model, Stats(Eigen::VectorXd::Zero(2), moments), {}, o, clips[0].X, 0, 1, 30.0);
  ASSERT_TRUE(rm.ok()) << rm.status();
  ASSERT_EQ(rm->codes.rows(), clips[0].X.rows());
  Eigen::MatrixXd delta = rm->codes * (model.V[1] - model.V[0]);
  delta.rowwise() -= delta.colwise().mean();
  EXPECT_LT((rm->X - (moved + delta)).norm(), 1e-12);
}

}  // namespace
}  // namespace toonstyle::style
