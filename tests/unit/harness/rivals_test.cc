// Tests for core/harness/rivals.h on synthetic data whose answers are known:
// copy is the identity, mean offset is exact when styles are pure offsets,
// affine recovers a planted map from time-warped copies, the bilinear model
// fills a held-out cell of a planted bilinear model; plus errors, notes,
// determinism and concurrent translation.
#include "core/harness/rivals.h"
#include "tests/unit/harness/translated_frames.h"

#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace toonstyle::harness {
namespace {

using ::testing::HasSubstr;

// Uniform in [-1, 1) from mt19937's raw output (portable across libraries).
double Uniform(std::mt19937& rng) { return rng() / 2147483648.0 - 1.0; }

Eigen::MatrixXd RandomMatrix(int rows, int cols, uint32_t seed) {
  std::mt19937 rng(seed);
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int c = 0; c < cols; ++c) m(i, c) = Uniform(rng);
  }
  return m;
}

// A #frames by 34 clip: every coordinate its own sinusoid plus a little
// jitter, so consecutive frames differ clearly (about 0.3 per joint) and the
// frames span all 34 dimensions with no near-degenerate direction.
Eigen::MatrixXd SmoothClip(int frames, uint32_t seed) {
  std::mt19937 rng(seed);
  Eigen::MatrixXd m(frames, kClipColumns);
  for (int c = 0; c < kClipColumns; ++c) {
    const double base = 0.5 * Uniform(rng);
    const double freq = 0.25 + 0.15 * Uniform(rng), phase = 3 * Uniform(rng);
    for (int t = 0; t < frames; ++t) {
      m(t, c) = base + 0.8 * std::sin(freq * t + phase) + 0.1 * Uniform(rng);
    }
  }
  return m;
}

LabeledClip Clip(Eigen::MatrixXd frames, int style, int content) {
  LabeledClip c;
  c.frames = std::move(frames);
  c.style = style;
  c.content = content;
  return c;
}

TEST(Rivals, CopyReturnsTheSourceExactly) {
  auto copy = MakeCopy();
  EXPECT_EQ(copy->name(), "copy");
  const LabeledClip src = Clip(SmoothClip(12, 1), 0, 0);
  ASSERT_TRUE(copy->Train({src, Clip(SmoothClip(9, 2), 1, 0)}, 2, 1).ok());
  absl::StatusOr<Eigen::MatrixXd> out = Frames(copy->Translate(src, 1));
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_TRUE(*out == src.frames);
}

TEST(Rivals, MeanOffsetRecoversPureOffsetStylesExactly) {
  const Eigen::MatrixXd offsets = RandomMatrix(3, kClipColumns, 7);
  std::vector<LabeledClip> clips;
  for (int s = 0; s < 3; ++s) {
    for (int c = 0; c < 2; ++c) {
      clips.push_back(Clip(
          SmoothClip(10 + 5 * c, 10 + c).rowwise() + offsets.row(s), s, c));
    }
  }
  auto method = MakeMeanOffset();
  ASSERT_TRUE(method->Train(clips, 3, 2).ok());
  // An unseen clip in style 0: its style-2 rendering is a pure re-offset.
  const Eigen::MatrixXd content = SmoothClip(17, 99);
  const LabeledClip src = Clip(content.rowwise() + offsets.row(0), 0, 1);
  absl::StatusOr<Eigen::MatrixXd> out = Frames(method->Translate(src, 2));
  ASSERT_TRUE(out.ok()) << out.status();
  const Eigen::MatrixXd want = content.rowwise() + offsets.row(2);
  EXPECT_LT((*out - want).cwiseAbs().maxCoeff(), 1e-12);
}

// Style 1 is x M + b of style 0, each target clip time-warped (every third
// frame shown twice). Content 3 is never seen in style 1.
struct AffineData {
  std::vector<LabeledClip> clips;
  Eigen::MatrixXd m;
  Eigen::RowVectorXd b;
  LabeledClip held_out;
};

AffineData MakeAffineData() {
  AffineData d;
  d.m = Eigen::MatrixXd::Identity(kClipColumns, kClipColumns) +
        0.01 * RandomMatrix(kClipColumns, kClipColumns, 3);
  d.b = 0.05 * RandomMatrix(1, kClipColumns, 4);
  for (int c = 0; c < 3; ++c) {
    const Eigen::MatrixXd x = SmoothClip(40, 20 + c);
    std::vector<int> warp;
    for (int i = 0; i < x.rows(); ++i) {
      warp.push_back(i);
      if (i % 3 == c % 3) warp.push_back(i);
    }
    Eigen::MatrixXd y(static_cast<int>(warp.size()), kClipColumns);
    for (size_t j = 0; j < warp.size(); ++j) {
      y.row(static_cast<int>(j)) = x.row(warp[j]) * d.m + d.b;
    }
    d.clips.push_back(Clip(x, 0, c));
    d.clips.push_back(Clip(y, 1, c));
  }
  d.held_out = Clip(SmoothClip(30, 77), 0, 3);
  d.clips.push_back(d.held_out);
  return d;
}

TEST(Rivals, AffineRecoversPlantedMapOnHeldOutContent) {
  const AffineData d = MakeAffineData();
  const Eigen::MatrixXd want = (d.held_out.frames * d.m).rowwise() + d.b;
  auto exact = MakeAffine(1e-10);
  ASSERT_TRUE(exact->Train(d.clips, 2, 4).ok());
  absl::StatusOr<Eigen::MatrixXd> out = Frames(exact->Translate(d.held_out, 1));
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_EQ(out->rows(), d.held_out.frames.rows());
  EXPECT_LT((*out - want).cwiseAbs().maxCoeff(), 1e-5);
  // The default ridge only pulls slightly towards the identity.
  auto ridged = MakeAffine();
  EXPECT_EQ(ridged->name(), "affine");
  ASSERT_TRUE(ridged->Train(d.clips, 2, 4).ok());
  absl::StatusOr<Eigen::MatrixXd> near = Frames(ridged->Translate(d.held_out, 1));
  ASSERT_TRUE(near.ok()) << near.status();
  const double shift = (want - d.held_out.frames).norm();
  EXPECT_LT((*near - want).norm(), 0.05 * shift);
  EXPECT_TRUE(ridged->notes().empty());
}

TEST(Rivals, AffineFallsBackToMeanOffsetWithoutSharedContent) {
  std::vector<LabeledClip> clips = {Clip(SmoothClip(10, 1), 0, 0),
                                    Clip(SmoothClip(12, 2), 1, 1)};
  auto affine = MakeAffine();
  auto offset = MakeMeanOffset();
  ASSERT_TRUE(affine->Train(clips, 2, 2).ok());
  ASSERT_TRUE(offset->Train(clips, 2, 2).ok());
  const LabeledClip src = Clip(SmoothClip(8, 3), 0, 1);
  absl::StatusOr<Eigen::MatrixXd> a = Frames(affine->Translate(src, 1));
  absl::StatusOr<Eigen::MatrixXd> o = Frames(offset->Translate(src, 1));
  ASSERT_TRUE(a.ok() && o.ok());
  EXPECT_TRUE(*a == *o);
  ASSERT_EQ(affine->notes().size(), 1u);
  EXPECT_THAT(affine->notes()[0], HasSubstr("mean offset"));
}

// Clips of exactly T frames from y_sc = A_s b_c; (style 2, content 3) held
// out of training.
constexpr int kT = 8, kJ = 3, kStyles = 4, kContents = 5;

Eigen::MatrixXd BilinearCell(int s, int c) {
  const Eigen::MatrixXd a = RandomMatrix(kT * kClipColumns, kJ, 100 + s);
  const Eigen::VectorXd b = RandomMatrix(kJ, 1, 200 + c);
  const Eigen::VectorXd y = a * b;
  return Eigen::Map<const Eigen::MatrixXd>(y.data(), kT, kClipColumns);
}

std::vector<LabeledClip> BilinearTraining() {
  std::vector<LabeledClip> clips;
  for (int s = 0; s < kStyles; ++s) {
    for (int c = 0; c < kContents; ++c) {
      if (s == 2 && c == 3) continue;
      clips.push_back(Clip(BilinearCell(s, c), s, c));
    }
  }
  return clips;
}

TEST(Rivals, BilinearFillsHeldOutCellAndBeatsMeanOffset) {
  const std::vector<LabeledClip> clips = BilinearTraining();
  auto bilinear = MakeBilinear(kJ, kT);
  EXPECT_EQ(bilinear->name(), "bilinear");
  ASSERT_TRUE(bilinear->Train(clips, kStyles, kContents).ok());
  auto offset = MakeMeanOffset();
  ASSERT_TRUE(offset->Train(clips, kStyles, kContents).ok());
  const LabeledClip src = Clip(BilinearCell(0, 3), 0, 3);
  const Eigen::MatrixXd truth = BilinearCell(2, 3);
  absl::StatusOr<Eigen::MatrixXd> out = Frames(bilinear->Translate(src, 2));
  absl::StatusOr<Eigen::MatrixXd> base = Frames(offset->Translate(src, 2));
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_TRUE(base.ok()) << base.status();
  const double rel = (*out - truth).norm() / truth.norm();
  const double rel_offset = (*base - truth).norm() / truth.norm();
  EXPECT_LT(rel, 1e-3);
  EXPECT_LT(rel, 0.1 * rel_offset);
}

TEST(Rivals, BilinearKeepsSourceFrameCountAndNotesDimCap) {
  auto bilinear = MakeBilinear(/*dim=*/8, kT);
  ASSERT_TRUE(bilinear->Train(BilinearTraining(), kStyles, kContents).ok());
  ASSERT_EQ(bilinear->notes().size(), 2u);
  EXPECT_THAT(bilinear->notes()[0], HasSubstr("capped at 5"));
  EXPECT_THAT(bilinear->notes()[1], HasSubstr("ALS sweeps"));
  absl::StatusOr<Eigen::MatrixXd> out =
      Frames(bilinear->Translate(Clip(SmoothClip(21, 5), 1, 0), 3));
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_EQ(out->rows(), 21);
  EXPECT_EQ(out->cols(), kClipColumns);
}

TEST(Rivals, BadInputsAreRejectedWithMessages) {
  const LabeledClip good = Clip(SmoothClip(5, 1), 0, 0);
  LabeledClip nan = good;
  nan.frames(2, 7) = std::nan("");
  LabeledClip narrow = good;
  narrow.frames = Eigen::MatrixXd::Zero(5, 33);
  LabeledClip empty = good;
  empty.frames.resize(0, kClipColumns);
  struct Case {
    std::vector<LabeledClip> clips;
    int styles;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{}, 2, "no training clips"},
      {{good, empty}, 2, "training clip 1 has no frames"},
      {{narrow}, 2, "33 columns"},
      {{good, nan}, 2, "frame 2 column 7 (joint 3 y) is not finite"},
      {{Clip(good.frames, 2, 0)}, 2, "style 2 out of range [0, 2)"},
      {{Clip(good.frames, 0, 5)}, 2, "content 5 out of range [0, 1)"},
      {{good}, 0, "num_styles >= 1"},
  };
  for (auto make : {MakeCopy, MakeMeanOffset}) {
    for (const Case& c : cases) {
      absl::Status s = make()->Train(c.clips, c.styles, 1);
      EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.message;
      EXPECT_THAT(std::string(s.message()), HasSubstr(c.message));
    }
  }
  EXPECT_THAT(std::string(MakeAffine(-1)->Train({good}, 1, 1).message()),
              HasSubstr("ridge"));
  EXPECT_THAT(std::string(MakeBilinear(0, 8)->Train({good}, 1, 1).message()),
              HasSubstr("dim >= 1"));

  auto method = MakeBilinear(2, 4);
  EXPECT_EQ(method->Translate(good, 0).status().code(),
            absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(method->Train({good}, 3, 1).ok());
  EXPECT_THAT(std::string(method->Translate(good, 3).status().message()),
              HasSubstr("target style 3 out of range"));
  EXPECT_THAT(std::string(method->Translate(nan, 0).status().message()),
              HasSubstr("source clip: frame 2 column 7"));
  // Style 1 is in range but was never trained.
  EXPECT_EQ(method->Translate(good, 1).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST(Rivals, TrainingAndTranslationAreDeterministic) {
  const AffineData d = MakeAffineData();
  const std::vector<LabeledClip> bil = BilinearTraining();
  for (int run = 0; run < 2; ++run) {
    auto a1 = MakeAffine(), a2 = MakeAffine();
    ASSERT_TRUE(a1->Train(d.clips, 2, 4).ok());
    ASSERT_TRUE(a2->Train(d.clips, 2, 4).ok());
    EXPECT_TRUE(a1->Translate(d.held_out, 1)->frames == a2->Translate(d.held_out, 1)->frames);
    auto b1 = MakeBilinear(kJ, kT), b2 = MakeBilinear(kJ, kT);
    ASSERT_TRUE(b1->Train(bil, kStyles, kContents).ok());
    ASSERT_TRUE(b2->Train(bil, kStyles, kContents).ok());
    const LabeledClip src = Clip(BilinearCell(1, 2), 1, 2);
    EXPECT_TRUE(b1->Translate(src, 0)->frames == b2->Translate(src, 0)->frames);
    EXPECT_TRUE(b1->Translate(src, 0)->frames == b1->Translate(src, 0)->frames);
  }
}

TEST(Rivals, AffineTranslatesConcurrentlyWithSameResult) {
  const AffineData d = MakeAffineData();
  auto affine = MakeAffine();
  ASSERT_TRUE(affine->Train(d.clips, 2, 4).ok());
  std::vector<Eigen::MatrixXd> results(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      absl::StatusOr<Eigen::MatrixXd> out = Frames(affine->Translate(d.held_out, 1));
      if (out.ok()) results[i] = *out;
    });
  }
  for (std::thread& t : threads) t.join();
  for (int i = 1; i < 4; ++i) EXPECT_TRUE(results[i] == results[0]);
  EXPECT_EQ(results[0].rows(), d.held_out.frames.rows());
}

}  // namespace
}  // namespace toonstyle::harness
