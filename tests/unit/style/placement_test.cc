// Tests of PlaceTranslation (core/style/placement.h) on sample clips unified
// to template space and perturbed by seeded noise, as a transfer's output:
// every bone at most its template length, a #frames by 2 root that keeps the
// feet off the ground's underside, with the source resampled when the
// translation's timing changed its length, and without a source root.
#include "core/style/placement.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/motion/resample.h"
#include "core/sample/motion_generator.h"
#include "core/skeleton/bones.h"
#include "core/skeleton/contacts.h"
#include "core/skeleton/unify.h"

namespace toonstyle::style {
namespace {

constexpr double kFps = 30;
// Template bones are ~0.1-0.25 long; a clamped one may come out a few ulps
// over its limit.
constexpr double kLengthTol = 1e-12;
// Template-unit positions summed over a clip's frames.
constexpr double kPositionTol = 1e-9;
// A transfer's error on the 34 coordinates: 2% of the standing height.
constexpr double kNoiseSd = 0.02;

constexpr int kAnkles[2] = {Index(Joint::kRAnkle), Index(Joint::kLAnkle)};

struct Source {
  Eigen::MatrixXd postures;  // template space, #frames by 34
  Eigen::MatrixXd root;      // template units relative to frame 0, #frames by 2
};

// A sample clip unified with its own estimated proportion (Eq. 4), its root
// in template units as the product passes it (core/style/translate.cc).
Source Unified(int character, const std::string& motion) {
  sample::SampleOptions o;
  o.fps = kFps;
  absl::StatusOr<SkeletonSequence> seq =
      sample::GenerateClip(sample::SampleCharacter(character, 7), motion, 0, o);
  EXPECT_TRUE(seq.ok()) << seq.status();
  absl::StatusOr<BodyProportion> body = EstimateProportion(*seq);
  EXPECT_TRUE(body.ok()) << body.status();
  absl::StatusOr<Unifier> u = Unifier::Create(*body);
  EXPECT_TRUE(u.ok()) << u.status();
  absl::StatusOr<UnifiedSequence> t = u->ToTemplate(*seq);
  EXPECT_TRUE(t.ok()) << t.status();
  return {t->templ.points, (t->root.rowwise() - t->root.row(0)) / StandingHeight(*body)};
}

Eigen::MatrixXd Perturbed(const Eigen::MatrixXd& p, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, kNoiseSd);
  Eigen::MatrixXd out = p;
  for (Eigen::Index i = 0; i < out.size(); ++i) out.data()[i] += noise(rng);
  return out;
}

// Every bone of every frame at most its template length; bones the
// translation left within it untouched, except that a swinging leg may be
// re-posed (KeepFootClearance), its thigh and shin keeping their lengths.
void ExpectTemplateBones(const Eigen::MatrixXd& placed, const Eigen::MatrixXd& translation) {
  const BodyProportion templ = TemplateProportion();
  const Eigen::MatrixXd len = BoneLengths(placed), in = BoneLengths(translation);
  const Eigen::MatrixXd bones = BoneVectors(placed), in_bones = BoneVectors(translation);
  auto leg = [](int j) {
    return j == Index(Joint::kRKnee) || j == Index(Joint::kRAnkle) || j == Index(Joint::kLKnee) ||
           j == Index(Joint::kLAnkle);
  };
  for (Eigen::Index f = 0; f < placed.rows(); ++f) {
    for (int j = 1; j < kNumJoints; ++j) {
      ASSERT_LE(len(f, j), templ.bone_length[j] + kLengthTol) << "frame " << f << " bone " << kJointNames[j];
      if (leg(j)) {
        ASSERT_NEAR(len(f, j), std::min(in(f, j), templ.bone_length[j]), 1e-9) << "frame " << f << " bone " << j;
        continue;
      }
      if (in(f, j) <= templ.bone_length[j]) {
        ASSERT_NEAR(bones(f, 2 * j), in_bones(f, 2 * j), kLengthTol) << "frame " << f << " bone " << j;
        ASSERT_NEAR(bones(f, 2 * j + 1), in_bones(f, 2 * j + 1), kLengthTol) << "frame " << f << " bone " << j;
      }
    }
  }
}

void ExpectNoAnkleBelow(const Eigen::MatrixXd& p, const Eigen::MatrixXd& root, double ground) {
  for (Eigen::Index t = 0; t < p.rows(); ++t) {
    for (int a : kAnkles) ASSERT_GE(root(t, 1) + p(t, 2 * a + 1), ground - kPositionTol) << "frame " << t;
  }
}

TEST(PlaceTranslation, BonesAtMostTemplateLengthsAndAFramesBy2Root) {
  for (int character = 0; character < 3; ++character) {
    for (const char* motion : {"walk", "jump", "wave"}) {
      const Source src = Unified(character, motion);
      for (uint32_t seed : {1u, 2u}) {
        SCOPED_TRACE(std::string(motion) + " of character " + std::to_string(character) + ", seed " +
                     std::to_string(seed));
        const Eigen::MatrixXd translation = Perturbed(src.postures, seed + 10 * character);
        ASSERT_GT(MaxBoneStretch(translation, TemplateProportion()).maxCoeff(), 1.05)
            << "the noise should stretch some bones";
        const PlacedClip placed = PlaceTranslation(translation, src.postures, src.root, kFps);
        ASSERT_EQ(placed.points.rows(), src.postures.rows());
        ASSERT_EQ(placed.points.cols(), kFeatureDim);
        ASSERT_EQ(placed.root.rows(), src.postures.rows());
        ASSERT_EQ(placed.root.cols(), 2);
        ASSERT_TRUE(placed.points.allFinite());
        ASSERT_TRUE(placed.root.allFinite());
        ExpectTemplateBones(placed.points, translation);
        EXPECT_EQ(placed.root(0, 0), src.root(0, 0));
        ExpectNoAnkleBelow(placed.points, placed.root, GroundLevel(src.postures, src.root));
      }
    }
  }
}

// The timing option changes a translation's length; the source is resampled
// onto it.
TEST(PlaceTranslation, TranslationWithOtherFrameCountResamplesTheSource) {
  for (const char* motion : {"walk", "jump"}) {
    const Source src = Unified(1, motion);
    const int n = static_cast<int>(src.postures.rows());
    for (int frames : {n * 3 / 4, n * 4 / 3}) {
      SCOPED_TRACE(std::string(motion) + " in " + std::to_string(frames) + " frames");
      const Eigen::MatrixXd translation = motion::ResampleLinear(Perturbed(src.postures, frames), frames);
      const PlacedClip placed = PlaceTranslation(translation, src.postures, src.root, kFps);
      ASSERT_EQ(placed.points.rows(), frames);
      ASSERT_EQ(placed.root.rows(), frames);
      ASSERT_EQ(placed.root.cols(), 2);
      ASSERT_TRUE(placed.root.allFinite());
      ExpectTemplateBones(placed.points, translation);
      const Eigen::MatrixXd src_p = motion::ResampleLinear(src.postures, frames);
      const Eigen::MatrixXd src_root = motion::ResampleLinear(src.root, frames);
      ExpectNoAnkleBelow(placed.points, placed.root, GroundLevel(src_p, src_root));
      // The body covers the source's ground: the same clip, retimed, travels
      // as far within a step (a third of the standing height).
      EXPECT_NEAR(placed.root(frames - 1, 0) - placed.root(0, 0), src.root(n - 1, 0) - src.root(0, 0), 0.33);
    }
  }
}

TEST(PlaceTranslation, SourceWithoutRootIsAStillRootAtTheOrigin) {
  const Source src = Unified(2, "walk");
  const int n = static_cast<int>(src.postures.rows());
  const Eigen::MatrixXd translation = Perturbed(src.postures, 5);
  const PlacedClip placed = PlaceTranslation(translation, src.postures, Eigen::MatrixXd(), kFps);
  ASSERT_EQ(placed.root.rows(), n);
  ASSERT_EQ(placed.root.cols(), 2);
  ASSERT_TRUE(placed.root.allFinite());
  ExpectTemplateBones(placed.points, translation);
  EXPECT_EQ(placed.root(0, 0), 0.0);
  const PlacedClip still = PlaceTranslation(translation, src.postures, Eigen::MatrixXd::Zero(n, 2), kFps);
  EXPECT_TRUE((placed.root.array() == still.root.array()).all());
  EXPECT_TRUE((placed.points.array() == still.points.array()).all());
  ExpectNoAnkleBelow(placed.points, placed.root, GroundLevel(src.postures, Eigen::MatrixXd::Zero(n, 2)));
  // Also with the timing changed.
  const Eigen::MatrixXd longer = motion::ResampleLinear(translation, n + 20);
  const PlacedClip retimed = PlaceTranslation(longer, src.postures, Eigen::MatrixXd(), kFps);
  ASSERT_EQ(retimed.root.rows(), n + 20);
  ASSERT_TRUE(retimed.root.allFinite());
  ExpectTemplateBones(retimed.points, longer);
}

}  // namespace
}  // namespace toonstyle::style
