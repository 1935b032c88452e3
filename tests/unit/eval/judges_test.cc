// Tests of the judges a translation cannot write: bone angles and their DTW
// (core/eval/bone_angles.h), bone-angle retrieval ranks, the dynamics
// descriptor (core/eval/dynamics_features.h) and the plausibility gate
// (core/eval/plausibility.h), on the generated sample clips unified to
// template space.
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/eval/bone_angles.h"
#include "core/eval/dynamics_features.h"
#include "core/eval/plausibility.h"
#include "core/sample/motion_generator.h"
#include "core/skeleton/bones.h"
#include "core/skeleton/unify.h"

namespace toonstyle::eval {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr double kPi = std::numbers::pi;
constexpr double kFps = 30;
// Angles of template-sized bones after a rotation or scaling: rounding only.
constexpr double kAngleTol = 1e-12;
// Sums of a few thousand such angle terms (DTW costs, mean errors).
constexpr double kCostTol = 1e-9;
// Normalized entries of the descriptor after a rescaling of the clip.
constexpr double kDescriptorTol = 1e-9;

// A sample clip in template space (unify.h) with its root in template units
// relative to frame 0, as the evaluation judges translations.
struct TemplateClip {
  Eigen::MatrixXd postures;  // #frames by 34, pelvis-relative
  Eigen::MatrixXd root;      // #frames by 2
};

TemplateClip Unified(int character, const std::string& motion, int clip = 0, int frames = 90) {
  sample::SampleOptions o;
  o.frames_per_clip = frames;
  o.fps = kFps;
  absl::StatusOr<SkeletonSequence> seq =
      sample::GenerateClip(sample::SampleCharacter(character, 7), motion, clip, o);
  EXPECT_TRUE(seq.ok()) << seq.status();
  absl::StatusOr<BodyProportion> body = EstimateProportion(*seq);
  EXPECT_TRUE(body.ok()) << body.status();
  absl::StatusOr<Unifier> u = Unifier::Create(*body);
  EXPECT_TRUE(u.ok()) << u.status();
  absl::StatusOr<UnifiedSequence> t = u->ToTemplate(*seq);
  EXPECT_TRUE(t.ok()) << t.status();
  TemplateClip out;
  out.postures = t->templ.points;
  out.root = (t->root.rowwise() - t->root.row(0)) / StandingHeight(*body);
  return out;
}

// Every joint of every frame rotated by `angle` and scaled by `scale` about
// (cx, cy).
Eigen::MatrixXd RotateScale(const Eigen::MatrixXd& p, double angle, double scale, double cx, double cy) {
  Eigen::MatrixXd out = p;
  const double c = std::cos(angle), s = std::sin(angle);
  for (Eigen::Index f = 0; f < p.rows(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const double x = p(f, 2 * j) - cx, y = p(f, 2 * j + 1) - cy;
      out(f, 2 * j) = cx + scale * (c * x - s * y);
      out(f, 2 * j + 1) = cy + scale * (s * x + c * y);
    }
  }
  return out;
}

// The right forearm turned by `angle` about the elbow in every frame.
Eigen::MatrixXd TurnRightForearm(const Eigen::MatrixXd& p, double angle) {
  Eigen::MatrixXd out = p;
  const int e = Index(Joint::kRElbow), w = Index(Joint::kRWrist);
  const double c = std::cos(angle), s = std::sin(angle);
  for (Eigen::Index f = 0; f < p.rows(); ++f) {
    const double x = p(f, 2 * w) - p(f, 2 * e), y = p(f, 2 * w + 1) - p(f, 2 * e + 1);
    out(f, 2 * w) = p(f, 2 * e) + c * x - s * y;
    out(f, 2 * w + 1) = p(f, 2 * e + 1) + s * x + c * y;
  }
  return out;
}

double WrappedDifference(double a, double b) { return std::remainder(a - b, 2 * kPi); }

void ExpectInvalid(const absl::Status& s, const std::string& part) {
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(std::string(s.message()), HasSubstr(part));
}

// --- Bone angles ---------------------------------------------------------

TEST(BoneAngles, RotatedOrScaledClipHasZeroErrorAgainstTheOriginal) {
  for (const char* motion : {"walk", "jump", "wave"}) {
    SCOPED_TRACE(motion);
    const TemplateClip c = Unified(1, motion);
    const Eigen::MatrixXd a = RelativeAngles(c.postures);
    ASSERT_EQ(a.rows(), c.postures.rows());
    ASSERT_EQ(a.cols(), kNumRelativeAngles);
    EXPECT_LE(a.maxCoeff(), kPi);
    EXPECT_GT(a.minCoeff(), -kPi);
    const Eigen::MatrixXd variants[] = {RotateScale(c.postures, 0.9, 1.0, 0.0, 0.0),
                                        RotateScale(c.postures, -2.5, 1.0, 0.3, -0.7),
                                        RotateScale(c.postures, 0.0, 2.5, 0.0, 0.0),
                                        RotateScale(c.postures, 1.7, 0.4, 5.0, 2.0)};
    for (const Eigen::MatrixXd& v : variants) {
      const Eigen::MatrixXd b = RelativeAngles(v);
      for (Eigen::Index f = 0; f < a.rows(); ++f) {
        for (int i = 0; i < kNumRelativeAngles; ++i)
          ASSERT_NEAR(WrappedDifference(a(f, i), b(f, i)), 0, kAngleTol) << "frame " << f << " angle " << i;
      }
      absl::StatusOr<AngleComparison> cmp = CompareAngles(c.postures, v);
      ASSERT_TRUE(cmp.ok()) << cmp.status();
      EXPECT_NEAR(cmp->dtw_cost, 0, kCostTol);
      EXPECT_NEAR(cmp->error_deg, 0, kCostTol);
    }
  }
}

// One of the 15 relative angles (forearm against upper arm) changes by d on
// every frame, so the mean error is d / 15 and the chord cost 2 sin(d/2) / 15.
TEST(BoneAngles, ForearmTurnedByDDegreesGivesAnErrorOfDOver15) {
  const TemplateClip c = Unified(0, "walk");
  for (double deg : {3.0, 15.0, 40.0}) {
    SCOPED_TRACE(std::to_string(deg) + " degrees");
    const double d = deg * kPi / 180;
    const Eigen::MatrixXd turned = TurnRightForearm(c.postures, d);
    const Eigen::MatrixXd a = RelativeAngles(c.postures), b = RelativeAngles(turned);
    int changed = 0;
    for (int i = 0; i < kNumRelativeAngles; ++i) {
      if (std::abs(WrappedDifference(b(0, i), a(0, i))) < kAngleTol) continue;
      ++changed;
      for (Eigen::Index f = 0; f < a.rows(); ++f)
        ASSERT_NEAR(WrappedDifference(b(f, i), a(f, i)), d, kAngleTol) << "frame " << f;
    }
    EXPECT_EQ(changed, 1);
    absl::StatusOr<AngleComparison> cmp = CompareAngles(c.postures, turned);
    ASSERT_TRUE(cmp.ok()) << cmp.status();
    EXPECT_NEAR(cmp->error_deg, deg / kNumRelativeAngles, kCostTol);
    EXPECT_NEAR(cmp->dtw_cost, 2 * std::sin(d / 2) / kNumRelativeAngles, kCostTol);
    // Comparing precomputed features gives the same.
    absl::StatusOr<AngleComparison> by_features =
        CompareAngles(AngleFeatures(c.postures), AngleFeatures(turned), /*features=*/true);
    ASSERT_TRUE(by_features.ok());
    EXPECT_EQ(by_features->error_deg, cmp->error_deg);
  }
}

TEST(BoneAngles, AngleFeaturesAreUnitVectorsOfTheAngles) {
  const TemplateClip c = Unified(2, "jump");
  const Eigen::MatrixXd a = RelativeAngles(c.postures), f = AngleFeatures(c.postures);
  ASSERT_EQ(f.cols(), 2 * kNumRelativeAngles);
  for (Eigen::Index t = 0; t < a.rows(); ++t) {
    for (int i = 0; i < kNumRelativeAngles; ++i) {
      EXPECT_NEAR(f(t, 2 * i), std::cos(a(t, i)), kAngleTol);
      EXPECT_NEAR(f(t, 2 * i + 1), std::sin(a(t, i)), kAngleTol);
    }
  }
}

TEST(RetrievalRank, GroupCostIsItsBestTiesCountAgainstTheTarget) {
  EXPECT_EQ(RetrievalRank({{0.4, 0.1}, {0.2}, {0.3}}, 0), 1);
  EXPECT_EQ(RetrievalRank({{0.4, 0.25}, {0.2}, {0.3}}, 0), 2);
  EXPECT_EQ(RetrievalRank({{0.4, 0.25}, {0.2}, {0.3}}, 2), 3);
  // A tie is not a retrieval.
  EXPECT_EQ(RetrievalRank({{0.2}, {0.2}}, 0), 2);
  EXPECT_EQ(RetrievalRank({{0.5}, {0.5}, {0.5}}, 1), 3);
  // Empty groups are skipped; an empty target group (or none) gives 0.
  EXPECT_EQ(RetrievalRank({{0.3}, {}, {0.1}}, 0), 2);
  EXPECT_EQ(RetrievalRank({{}, {0.1}}, 0), 0);
  EXPECT_EQ(RetrievalRank({{0.1}}, 1), 0);
  EXPECT_EQ(RetrievalRank({{0.1}}, -1), 0);
}

TEST(RetrievalRank, ClipAmongGroupsContainingItselfRanksFirst) {
  const std::vector<std::string> motions = {"walk", "jump", "wave", "kick"};
  for (size_t q = 0; q < motions.size(); ++q) {
    SCOPED_TRACE(motions[q]);
    const TemplateClip query = Unified(0, motions[q]);
    std::vector<std::vector<double>> costs(motions.size());
    for (size_t g = 0; g < motions.size(); ++g) {
      for (int clip : {0, 1}) {
        absl::StatusOr<AngleComparison> cmp = CompareAngles(query.postures, Unified(0, motions[g], clip).postures);
        ASSERT_TRUE(cmp.ok()) << cmp.status();
        costs[g].push_back(cmp->dtw_cost);
      }
    }
    EXPECT_EQ(costs[q][0], 0.0);  // the query itself
    EXPECT_EQ(RetrievalRank(costs, static_cast<int>(q)), 1);
    // Another target ranks behind the query's own group.
    EXPECT_GT(RetrievalRank(costs, static_cast<int>((q + 1) % motions.size())), 1);
  }
}

// --- Dynamics descriptor -------------------------------------------------

Eigen::VectorXd Descriptor(const Eigen::MatrixXd& frames, double fps, const Eigen::MatrixXd* root = nullptr) {
  absl::StatusOr<Eigen::VectorXd> d = DynamicsDescriptor(frames, fps, root);
  EXPECT_TRUE(d.ok()) << d.status();
  return d.ok() ? *d : Eigen::VectorXd();
}

TEST(DynamicsDescriptor, UnchangedByScalingAboutThePelvisOrAConstantOffset) {
  for (const char* motion : {"walk", "jump", "wave"}) {
    SCOPED_TRACE(motion);
    const TemplateClip c = Unified(2, motion);
    // World positions, so that the pelvis moves.
    Eigen::MatrixXd world = c.postures;
    for (int j = 0; j < kNumJoints; ++j) world.middleCols(2 * j, 2) += c.root;
    const Eigen::VectorXd d = Descriptor(world, kFps, &c.root);
    ASSERT_EQ(d.size(), kDynamicsDim);

    Eigen::MatrixXd scaled = world;  // 2 x about each frame's pelvis
    for (int j = 0; j < kNumJoints; ++j) scaled.middleCols(2 * j, 2) = c.root + 2 * (world.middleCols(2 * j, 2) - c.root);
    const Eigen::MatrixXd root2 = 2 * c.root;
    EXPECT_LE((Descriptor(scaled, kFps, &root2) - d).cwiseAbs().maxCoeff(), kDescriptorTol);

    Eigen::MatrixXd shifted = world;  // every joint of every posture moved by (3, -1.5)
    for (int j = 0; j < kNumJoints; ++j) {
      shifted.col(2 * j).array() += 3.0;
      shifted.col(2 * j + 1).array() -= 1.5;
    }
    EXPECT_LE((Descriptor(shifted, kFps, &c.root) - d).cwiseAbs().maxCoeff(), kDescriptorTol);
    // A constant added to every posture, coordinate by coordinate (a change
    // of the clip's mean posture), leaves every velocity entry alone.
    std::mt19937 rng(11);
    std::normal_distribution<double> offset(0, 0.1);
    Eigen::RowVectorXd mean_change(kFeatureDim);
    for (int k = 0; k < kFeatureDim; ++k) mean_change(k) = offset(rng);
    const Eigen::MatrixXd moved = world.rowwise() + mean_change;
    const Eigen::VectorXd dm = Descriptor(moved, kFps, &c.root);
    EXPECT_LE((dm - d).head(kDynAngleOffset).cwiseAbs().maxCoeff(), kDescriptorTol);
    EXPECT_LE((dm - d).tail(2).cwiseAbs().maxCoeff(), kDescriptorTol);
  }
}

TEST(DynamicsDescriptor, HasTheDocumentedLayout) {
  const TemplateClip c = Unified(0, "walk");
  const Eigen::VectorXd d = Descriptor(c.postures, kFps, &c.root);
  ASSERT_EQ(d.size(), 104);
  ASSERT_EQ(kDynamicsDim, 104);
  EXPECT_EQ(kDynActivityOffset, 45);
  EXPECT_EQ(kDynCoordinationOffset, 54);
  EXPECT_EQ(kDynAngleOffset, 72);
  EXPECT_EQ(kDynTravelOffset, 102);
  for (size_t j = 0; j < kSpectrumJoints.size(); ++j) {
    const Eigen::VectorXd row = d.segment(kDynSpectrumOffset + kNumBands * static_cast<int>(j), kNumBands);
    EXPECT_GE(row.minCoeff(), 0) << "joint " << j;
    EXPECT_NEAR(row.sum(), 1, kDescriptorTol) << "joint " << j;
  }
  const Eigen::VectorXd activity = d.segment(kDynActivityOffset, kSpectrumJoints.size());
  EXPECT_GE(activity.minCoeff(), 0);
  EXPECT_NEAR(activity.sum(), 1, kDescriptorTol);
  // The wrists and ankles of a walk move more than the head.
  EXPECT_GT(activity(1), activity(0));
  EXPECT_GT(activity(5), activity(0));
  // Correlations are normalized; a walk's ankles move in antiphase at lag 0.
  const Eigen::VectorXd corr = d.segment(kDynCoordinationOffset, kDynTravelOffset - kDynCoordinationOffset);
  EXPECT_LE(corr.cwiseAbs().maxCoeff(), 1 + kDescriptorTol);
  EXPECT_LT(d(kDynCoordinationOffset + 3 * 1 + 1), -0.5);
  // The walk travels along +x (its bob adds speed but no mean velocity).
  EXPECT_GT(d(kDynTravelOffset), 0.9);
  EXPECT_LT(std::abs(d(kDynTravelOffset + 1)), 0.05);
  EXPECT_LE(d.tail(2).norm(), 1 + kDescriptorTol);
  EXPECT_TRUE(Descriptor(c.postures, kFps).tail(2).isZero(0));

  // A still clip: uniform spectra and activity, no correlation.
  const Eigen::MatrixXd still = c.postures.topRows(1).replicate(40, 1);
  const Eigen::VectorXd s = Descriptor(still, kFps);
  EXPECT_TRUE(s.head(kDynActivityOffset).isApproxToConstant(1.0 / kNumBands));
  EXPECT_TRUE(s.segment(kDynActivityOffset, 9).isApproxToConstant(1.0 / 9));
  EXPECT_TRUE(s.tail(kDynamicsDim - kDynCoordinationOffset).isZero(0));
}

// Played twice as fast, every frequency doubles: the octave bands' power
// moves one band up.
TEST(DynamicsDescriptor, TwiceAsFastShiftsSpectrumPowerToHigherBands) {
  const TemplateClip c = Unified(1, "walk", 0, 180);
  const Eigen::VectorXd slow = Descriptor(c.postures, kFps);
  const Eigen::VectorXd fast = Descriptor(c.postures, 2 * kFps);
  double mean_shift = 0;
  for (size_t j = 0; j < kSpectrumJoints.size(); ++j) {
    SCOPED_TRACE("joint " + std::to_string(j));
    const int o = kDynSpectrumOffset + kNumBands * static_cast<int>(j);
    double cs = 0, cf = 0;  // spectral centroids, in bands
    for (int b = 0; b < kNumBands; ++b) {
      cs += b * slow(o + b);
      cf += b * fast(o + b);
    }
    EXPECT_GT(cf, cs);
    mean_shift += (cf - cs) / kSpectrumJoints.size();
    // Band b at 30 fps is band b + 1 at 60 fps, all by the same factor (the
    // normalization).
    const double ratio = fast(o + 1) / slow(o);
    for (int b = 0; b + 1 < kNumBands; ++b)
      EXPECT_NEAR(fast(o + b + 1), ratio * slow(o + b), 1e-9) << "band " << b;
  }
  EXPECT_GT(mean_shift, 0.5);
}

TEST(DynamicsDescriptor, RejectsBadInputWithMessages) {
  const TemplateClip c = Unified(0, "wave");
  ExpectInvalid(DynamicsDescriptor(c.postures.leftCols(33), kFps).status(), "33 columns");
  ExpectInvalid(DynamicsDescriptor(c.postures.topRows(1), kFps).status(), "1 frames");
  ExpectInvalid(DynamicsDescriptor(c.postures, 0).status(), "fps 0");
  ExpectInvalid(DynamicsDescriptor(c.postures, std::nan("")).status(), "fps");
  Eigen::MatrixXd bad = c.postures;
  bad(7, 12) = std::nan("");
  ExpectInvalid(DynamicsDescriptor(bad, kFps).status(), "non-finite");
  const Eigen::MatrixXd short_root = c.root.topRows(3);
  ExpectInvalid(DynamicsDescriptor(c.postures, kFps, &short_root).status(), "root is 3 by 2");
  const Eigen::MatrixXd empty_root;
  EXPECT_TRUE(DynamicsDescriptor(c.postures, kFps, &empty_root).ok());
}

// --- Plausibility gate ---------------------------------------------------

Plausibility Measure(const Eigen::MatrixXd& p, const Eigen::MatrixXd& root) {
  return MeasurePlausibility(p, root, kFps, TemplateProportion());
}

TEST(PlausibilityGate, EverySampleClipPassesAgainstItself) {
  for (int character = 0; character < 3; ++character) {
    for (const char* motion : {"walk", "run", "jump", "wave", "kick"}) {
      SCOPED_TRACE(std::string(motion) + " of character " + std::to_string(character));
      const TemplateClip c = Unified(character, motion);
      const Plausibility m = Measure(c.postures, c.root);
      // The generator keeps every bone at its length: no stretch at all.
      EXPECT_EQ(m.stretch, 0);
      std::string why = "unset";
      EXPECT_TRUE(PassesGate(m, m, {}, &why)) << why;
      EXPECT_EQ(why, "");
    }
  }
}

TEST(PlausibilityGate, OneBoneTenPercentTooLongFailsAsStretched) {
  const TemplateClip c = Unified(1, "walk");
  Eigen::MatrixXd p = c.postures;
  const int e = Index(Joint::kRElbow), w = Index(Joint::kRWrist);
  p.middleCols(2 * w, 2) = p.middleCols(2 * e, 2) + 1.1 * (p.middleCols(2 * w, 2) - p.middleCols(2 * e, 2));
  const Plausibility source = Measure(c.postures, c.root), clip = Measure(p, c.root);
  EXPECT_EQ(clip.stretch, 1.0);
  std::string why;
  EXPECT_FALSE(PassesGate(clip, source, {}, &why));
  EXPECT_THAT(why, HasSubstr("stretched"));
  EXPECT_THAT(why, Not(HasSubstr("skating")));
  EXPECT_THAT(why, Not(HasSubstr("drift")));
}

TEST(PlausibilityGate, SlidingPlantedFeetFailAsSkating) {
  // A standing clip and a kick (its support foot planted throughout)
  // dragged forward at 0.3 standing heights per second.
  const TemplateClip wave = Unified(0, "wave"), kick = Unified(1, "kick");
  auto drag = [](const Eigen::MatrixXd& root) {
    Eigen::MatrixXd out = root;
    for (Eigen::Index t = 0; t < out.rows(); ++t) out(t, 0) += 0.3 * t / kFps;
    return out;
  };
  const Eigen::MatrixXd dragged = drag(wave.root);
  const struct {
    const char* name;
    const TemplateClip& source;
    Eigen::MatrixXd root;
  } cases[] = {{"standing", wave, dragged}, {"kick", kick, drag(kick.root)}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const Plausibility source = Measure(c.source.postures, c.source.root);
    const Plausibility clip = Measure(c.source.postures, c.root);
    std::string why;
    EXPECT_FALSE(PassesGate(clip, source, {}, &why));
    EXPECT_THAT(why, HasSubstr("skating"));
    EXPECT_THAT(why, Not(HasSubstr("stretched")));
    EXPECT_THAT(why, Not(HasSubstr("drift")));
  }
  // Both ankles of the dragged stance slide at 0.3/s on the ground.
  EXPECT_NEAR(Measure(wave.postures, dragged).skating, 2 * 0.3, 0.1 * 2 * 0.3);
}

TEST(PlausibilityGate, SteadilySinkingGroundFailsAsDrift) {
  const TemplateClip c = Unified(2, "wave");
  Eigen::MatrixXd sinking = c.root;
  constexpr double kSinkPerSecond = 0.1;  // standing heights
  for (Eigen::Index t = 0; t < sinking.rows(); ++t) sinking(t, 1) -= kSinkPerSecond * t / kFps;
  const Plausibility source = Measure(c.postures, c.root), clip = Measure(c.postures, sinking);
  // Window minima one second long, half a second apart, over 3 s of clip:
  // the first and last are 2 s apart.
  EXPECT_NEAR(clip.drift, 2 * kSinkPerSecond, 0.1 * 2 * kSinkPerSecond);
  std::string why;
  EXPECT_FALSE(PassesGate(clip, source, {}, &why));
  EXPECT_THAT(why, HasSubstr("drift"));
  EXPECT_THAT(why, Not(HasSubstr("stretched")));
  EXPECT_THAT(why, Not(HasSubstr("skating")));
}

TEST(PlausibilityGate, ThresholdsAreRelativeToTheSource) {
  const PlausibilityOptions o;
  const Plausibility source{0.1, 0.2, 0.05};
  constexpr double kEps = 1e-9;
  Plausibility at_limit{source.stretch + o.stretch_margin - kEps,
                        o.skate_factor * source.skating + o.skate_margin - kEps,
                        source.drift + o.drift_margin - kEps};
  std::string why;
  EXPECT_TRUE(PassesGate(at_limit, source, o, &why)) << why;
  Plausibility over = at_limit;
  over.stretch += 2 * kEps;
  EXPECT_FALSE(PassesGate(over, source, o, &why));
  EXPECT_THAT(why, HasSubstr("stretched"));
  over = at_limit;
  over.skating += 2 * kEps;
  EXPECT_FALSE(PassesGate(over, source, o, &why));
  EXPECT_THAT(why, HasSubstr("skating"));
  over = at_limit;
  over.drift += 2 * kEps;
  EXPECT_FALSE(PassesGate(over, source, o, &why));
  EXPECT_THAT(why, HasSubstr("drift"));
  // Every failed measure is named.
  over = {1, 5, 1};
  EXPECT_FALSE(PassesGate(over, source, o, &why));
  EXPECT_THAT(why, HasSubstr("stretched"));
  EXPECT_THAT(why, HasSubstr("skating"));
  EXPECT_THAT(why, HasSubstr("drift"));
  EXPECT_FALSE(PassesGate(over, source, o, nullptr));
}

}  // namespace
}  // namespace toonstyle::eval
