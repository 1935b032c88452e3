// Tests of the NNSF translation methods of the evaluation
// (core/harness/nnsf_methods.h) on synthetic template-space clips: two styles
// (a per-coordinate offset, and style 1 moves at half the speed) times two
// contents (one or two cycles of a sinusoid per clip). Training in the paper
// and aligned modes, translation shapes, timing, codes, errors before
// training, and the process-wide training cache (methods that differ only in
// how they translate share one training, methods that differ in training do
// not).
#include "core/harness/nnsf_methods.h"
#include "tests/unit/harness/translated_frames.h"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace toonstyle::harness {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;
constexpr int kFrames0 = 30;  // style 0's clip length; style 1's is twice that

double Base(int style, int column) { return 0.3 * std::sin(1.7 * column + 2.0 * style); }

// Values within [-0.7, 0.7].
LabeledClip MakeClip(int style, int content, double phase_shift = 0.0) {
  const int frames = kFrames0 * (style + 1);
  LabeledClip c;
  c.style = style;
  c.content = content;
  c.fps = 30;
  c.frames.resize(frames, kClipColumns);
  for (int t = 0; t < frames; ++t) {
    const double u = static_cast<double>(t) / (frames - 1);
    for (int j = 0; j < kClipColumns; ++j) {
      c.frames(t, j) =
          Base(style, j) + 0.4 * std::sin(2 * kPi * (content + 1) * u + 0.9 * j + phase_shift);
    }
  }
  return c;
}

std::vector<LabeledClip> TrainingClips() {
  std::vector<LabeledClip> clips;
  for (int s = 0; s < 2; ++s) {
    for (int m = 0; m < 2; ++m) clips.push_back(MakeClip(s, m));
  }
  return clips;
}

// These clips are signals, not bodies: the tests check the transfer itself,
// so the placement on the template skeleton (tested on bodies in
// StyleModel.EveryTranslationIsASkeletonOnTheTargetsBones and by the gate in
// RunTranslationEval.CopyIsTheSanityRowAndTheDefaultIsASkeletonOnTheGround)
// is off.
NnsfMethodOptions FastOptions(const std::string& mode) {
  NnsfMethodOptions o;
  o.place = false;
  o.name = "nnsf_" + mode;
  o.nnsf.mode = mode;
  o.nnsf.rank = 6;
  o.nnsf.max_iter = 150;
  o.nnsf.pooled_iter = 150;
  o.nnsf.encode_iter = 150;
  o.nnsf.alpha = 0.001;
  return o;
}

Eigen::RowVectorXd MeanPosture(const Eigen::MatrixXd& m) { return m.colwise().mean(); }

Eigen::RowVectorXd BaseRow(int style) {
  Eigen::RowVectorXd b(kClipColumns);
  for (int j = 0; j < kClipColumns; ++j) b(j) = Base(style, j);
  return b;
}

TEST(NnsfMethod, TrainsAndTranslatesInPaperAndAlignedModes) {
  const std::vector<LabeledClip> clips = TrainingClips();
  for (const std::string mode : {"paper", "aligned"}) {
    auto method = MakeNnsfMethod(FastOptions(mode));
    EXPECT_EQ(method->name(), "nnsf_" + mode);
    absl::Status trained = method->Train(clips, 2, 2);
    ASSERT_TRUE(trained.ok()) << mode << ": " << trained;
    const double rmse = method->training_rmse();
    EXPECT_TRUE(std::isfinite(rmse)) << mode;
    EXPECT_LT(rmse, 0.05) << mode;
    EXPECT_GT(rmse, 0.0) << mode;
    EXPECT_TRUE(method->notes().empty()) << mode;  // nothing clipped: features in [0.5, 2.5]
    for (int m = 0; m < 2; ++m) {
      const LabeledClip src = MakeClip(0, m, 0.3);  // not a training clip
      absl::StatusOr<Eigen::MatrixXd> t = Frames(method->Translate(src, 1));
      ASSERT_TRUE(t.ok()) << mode << ": " << t.status();
      ASSERT_EQ(t->rows(), src.frames.rows()) << mode;
      ASSERT_EQ(t->cols(), kClipColumns) << mode;
      EXPECT_TRUE(t->allFinite()) << mode;
      // The style is an offset: the translation moves towards style 1's
      // (barely in paper mode, whose V_c drift apart; most of the way when
      // aligned frames share their codes).
      const double before = (MeanPosture(src.frames) - BaseRow(1)).norm();
      const double after = (MeanPosture(*t) - BaseRow(1)).norm();
      EXPECT_LT(after, (mode == "aligned" ? 0.3 : 1.0) * before) << mode << ", content " << m;
      absl::StatusOr<Eigen::MatrixXd> back = Frames(method->Translate(MakeClip(1, m), 0));
      ASSERT_TRUE(back.ok()) << mode << ": " << back.status();
      EXPECT_EQ(back->rows(), 2 * kFrames0) << mode;  // no timing: the source's length
      absl::StatusOr<Eigen::MatrixXd> codes = method->Codes(src);
      ASSERT_TRUE(codes.ok()) << mode << ": " << codes.status();
      EXPECT_EQ(codes->rows(), src.frames.rows()) << mode;
      EXPECT_EQ(codes->cols(), 6) << mode;
      EXPECT_GE(codes->minCoeff(), 0.0) << mode;
      EXPECT_TRUE(codes->allFinite()) << mode;
    }
  }
}

TEST(NnsfMethod, TimingWarpsTheClipByTheStylesTempo) {
  NnsfMethodOptions o = FastOptions("paper");
  o.nnsf.timing = true;
  auto method = MakeNnsfMethod(o);
  ASSERT_TRUE(method->Train(TrainingClips(), 2, 2).ok());
  absl::StatusOr<Eigen::MatrixXd> slower = Frames(method->Translate(MakeClip(0, 1), 1));
  ASSERT_TRUE(slower.ok()) << slower.status();
  EXPECT_EQ(slower->rows(), 2 * kFrames0);  // style 1 takes twice as long
  EXPECT_EQ(slower->cols(), kClipColumns);
  EXPECT_TRUE(slower->allFinite());
  absl::StatusOr<Eigen::MatrixXd> faster = Frames(method->Translate(MakeClip(1, 0), 0));
  ASSERT_TRUE(faster.ok()) << faster.status();
  EXPECT_EQ(faster->rows(), kFrames0);
  absl::StatusOr<Eigen::MatrixXd> same = Frames(method->Translate(MakeClip(0, 0), 0));
  ASSERT_TRUE(same.ok()) << same.status();
  EXPECT_EQ(same->rows(), kFrames0);
}

TEST(NnsfMethod, TranslateAndCodesBeforeTrainAreFailedPrecondition) {
  auto method = MakeNnsfMethod(FastOptions("paper"));
  EXPECT_EQ(method->Translate(MakeClip(0, 0), 1).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(method->Codes(MakeClip(0, 0)).status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(std::isnan(method->training_rmse()));
  // A failed Train leaves it untrained.
  std::vector<LabeledClip> bad = TrainingClips();
  bad[2].frames = Eigen::MatrixXd::Zero(10, 33);
  EXPECT_EQ(method->Train(bad, 2, 2).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(method->Translate(MakeClip(0, 0), 1).status().code(),
            absl::StatusCode::kFailedPrecondition);
  NnsfMethodOptions bad_options = FastOptions("paper");
  bad_options.nnsf.mode = "bogus";
  auto bogus = MakeNnsfMethod(bad_options);
  absl::Status s = bogus->Train(TrainingClips(), 2, 2);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("unknown mode 'bogus'"));
  EXPECT_EQ(bogus->Translate(MakeClip(0, 0), 1).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST(NnsfMethod, StyleWithoutTrainingClipsIsFailedPrecondition) {
  auto method = MakeNnsfMethod(FastOptions("paper"));
  ASSERT_TRUE(method->Train(TrainingClips(), 3, 2).ok());  // style 2 never shown
  EXPECT_EQ(method->Translate(MakeClip(0, 0), 2).status().code(),
            absl::StatusCode::kFailedPrecondition);
  LabeledClip from_unseen = MakeClip(0, 0);
  from_unseen.style = 2;
  EXPECT_EQ(method->Translate(from_unseen, 0).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(method->Translate(MakeClip(0, 0), 3).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(method->Codes(from_unseen).ok());
  EXPECT_TRUE(method->Translate(MakeClip(0, 0), 1).ok());
}

TEST(NnsfMethod, MethodsDifferingOnlyInTransferShareTrainingButTranslateDifferently) {
  const std::vector<LabeledClip> clips = TrainingClips();
  NnsfMethodOptions codes_options = FastOptions("aligned");
  codes_options.nnsf.transfer = "codes";
  NnsfMethodOptions residual_options = codes_options;
  residual_options.name = "nnsf_residual";
  residual_options.nnsf.transfer = "residual";
  auto codes = MakeNnsfMethod(codes_options);
  auto residual = MakeNnsfMethod(residual_options);
  auto codes_again = MakeNnsfMethod(codes_options);
  ASSERT_TRUE(codes->Train(clips, 2, 2).ok());
  ASSERT_TRUE(residual->Train(clips, 2, 2).ok());  // the cached training
  ASSERT_TRUE(codes_again->Train(clips, 2, 2).ok());
  EXPECT_EQ(codes->training_rmse(), residual->training_rmse());

  const LabeledClip src = MakeClip(0, 1, 0.5);
  absl::StatusOr<Eigen::MatrixXd> a = Frames(codes->Translate(src, 1));
  absl::StatusOr<Eigen::MatrixXd> b = Frames(residual->Translate(src, 1));
  absl::StatusOr<Eigen::MatrixXd> c = Frames(codes_again->Translate(src, 1));
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(a->rows(), b->rows());
  EXPECT_GT((*a - *b).norm(), 1e-6);
  EXPECT_TRUE(*a == *c);
  // Both use the same codes of the source.
  absl::StatusOr<Eigen::MatrixXd> ua = codes->Codes(src), ub = residual->Codes(src);
  ASSERT_TRUE(ua.ok() && ub.ok());
  EXPECT_TRUE(*ua == *ub);

  // Residual transfer into the source's own style keeps the source.
  absl::StatusOr<Eigen::MatrixXd> own = Frames(residual->Translate(src, 0));
  ASSERT_TRUE(own.ok()) << own.status();
  EXPECT_LT((*own - src.frames).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(NnsfMethod, DifferentTrainingOptionsAreNotServedFromTheCache) {
  const std::vector<LabeledClip> clips = TrainingClips();
  NnsfMethodOptions six = FastOptions("paper");
  NnsfMethodOptions four = six;
  four.nnsf.rank = 4;
  NnsfMethodOptions aligned = FastOptions("aligned");
  auto m6 = MakeNnsfMethod(six), m4 = MakeNnsfMethod(four), ma = MakeNnsfMethod(aligned);
  ASSERT_TRUE(m6->Train(clips, 2, 2).ok());
  ASSERT_TRUE(m4->Train(clips, 2, 2).ok());
  ASSERT_TRUE(ma->Train(clips, 2, 2).ok());
  const LabeledClip src = MakeClip(0, 0);
  absl::StatusOr<Eigen::MatrixXd> c6 = m6->Codes(src), c4 = m4->Codes(src);
  ASSERT_TRUE(c6.ok() && c4.ok());
  EXPECT_EQ(c6->cols(), 6);
  EXPECT_EQ(c4->cols(), 4);
  absl::StatusOr<Eigen::MatrixXd> t6 = Frames(m6->Translate(src, 1)), ta = Frames(ma->Translate(src, 1));
  ASSERT_TRUE(t6.ok() && ta.ok());
  EXPECT_GT((*t6 - *ta).norm(), 1e-9);
  // Other data: another training, too.
  std::vector<LabeledClip> shifted = clips;
  shifted[0] = MakeClip(0, 0, 0.7);
  auto m6b = MakeNnsfMethod(six);
  ASSERT_TRUE(m6b->Train(shifted, 2, 2).ok());
  EXPECT_NE(m6b->training_rmse(), m6->training_rmse());
}

TEST(NnsfMethod, IndependentNmfTrainsAndTranslates) {
  NnsfMethodOptions o = FastOptions("paper");
  o.name = "nmf";
  o.independent = true;
  auto method = MakeNnsfMethod(o);
  ASSERT_TRUE(method->Train(TrainingClips(), 2, 2).ok());
  EXPECT_TRUE(std::isfinite(method->training_rmse()));
  EXPECT_LT(method->training_rmse(), 0.1);
  absl::StatusOr<Eigen::MatrixXd> t = Frames(method->Translate(MakeClip(0, 0), 1));
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->rows(), kFrames0);
  EXPECT_TRUE(t->allFinite());
}

}  // namespace
}  // namespace toonstyle::harness
