// Tests of the sample library: shape and labels, determinism, exact bone
// lengths, the signature of each motion class, and option validation.
#include "core/sample/motion_generator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

namespace toonstyle::sample {
namespace {

using ::testing::HasSubstr;

// Forward kinematics only rotates bones, so lengths agree to rounding.
constexpr double kBoneTolerance = 1e-9;

SkeletonSequence Clip(int character, const std::string& cls, int clip = 0,
                      int frames = 90) {
  SampleOptions o;
  o.frames_per_clip = frames;
  auto s = GenerateClip(SampleCharacter(character, o.seed), cls, clip, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *s : SkeletonSequence{};
}

TEST(SampleLibrary, CoversEveryPairWithLabelsAndShapes) {
  SampleOptions o;
  auto lib = GenerateSampleLibrary(o);
  ASSERT_TRUE(lib.ok()) << lib.status();
  ASSERT_EQ(lib->size(), 3u * 3u * 2u);
  std::set<std::pair<std::string, std::string>> pairs;
  for (const SkeletonSequence& s : *lib) {
    pairs.insert({s.character, s.motion_class});
    EXPECT_EQ(s.space, CoordinateSpace::kWorld);
    EXPECT_EQ(s.unit, "cm");
    EXPECT_EQ(s.fps, 30.0);
    ASSERT_EQ(s.points.rows(), 90);
    ASSERT_EQ(s.points.cols(), kFeatureDim);
    ASSERT_EQ(s.confidence.rows(), 90);
    ASSERT_EQ(s.confidence.cols(), kNumJoints);
    EXPECT_TRUE(s.points.allFinite());
    EXPECT_EQ(s.confidence.minCoeff(), 1.0);
  }
  EXPECT_EQ(pairs.size(), 9u);
  EXPECT_TRUE(pairs.count({"bouncy", "walk"}));
  EXPECT_TRUE(pairs.count({"slouch", "jump"}));
  EXPECT_TRUE(pairs.count({"stiff", "wave"}));
  EXPECT_EQ(lib->front().character, "bouncy");
  EXPECT_EQ(lib->front().motion_class, "walk");
}

TEST(SampleLibrary, DeterministicForASeedAndDifferentAcrossSeeds) {
  SampleOptions o;
  o.num_characters = 4;  // includes a generated character
  o.motion_classes = {"walk", "kick"};
  auto a = GenerateSampleLibrary(o);
  auto b = GenerateSampleLibrary(o);
  o.seed = 8;
  auto c = GenerateSampleLibrary(o);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_EQ(a->size(), b->size());
  for (size_t i = 0; i < a->size(); ++i) {
    EXPECT_EQ((*a)[i].points, (*b)[i].points) << "clip " << i;
    EXPECT_GT(((*a)[i].points - (*c)[i].points).cwiseAbs().maxCoeff(), 0.1)
        << "clip " << i;
  }
}

TEST(SampleLibrary, BoneLengthsConstantPerCharacterAndDistinctAcross) {
  SampleOptions o;
  o.num_characters = 6;
  o.motion_classes = {"walk", "run", "jump", "wave", "kick"};
  o.clips_per_pair = 1;
  o.frames_per_clip = 60;
  auto lib = GenerateSampleLibrary(o);
  ASSERT_TRUE(lib.ok()) << lib.status();
  const auto traits = SampleCharacters(o.num_characters, o.seed);
  for (const SkeletonSequence& s : *lib) {
    const auto it = std::find_if(traits.begin(), traits.end(),
                                 [&](const auto& t) { return t.name == s.character; });
    ASSERT_NE(it, traits.end()) << s.character;
    const auto expected = BoneLengths(*it);
    for (int f = 0; f < s.num_frames(); ++f) {
      for (int j = 1; j < kNumJoints; ++j) {
        const double len = (s.at(f, j) - s.at(f, kJointParents[j])).norm();
        ASSERT_NEAR(len, expected[j - 1], kBoneTolerance)
            << s.character << " " << s.motion_class << " frame " << f
            << " bone " << kJointNames[j];
      }
    }
  }
  for (size_t a = 0; a < traits.size(); ++a) {
    for (size_t b = 0; b < a; ++b) {
      const auto la = BoneLengths(traits[a]), lb = BoneLengths(traits[b]);
      double diff = 0;
      for (int k = 0; k < kNumBones; ++k) {
        diff = std::max(diff, std::abs(la[k] - lb[k]));
      }
      EXPECT_GT(diff, 1.0) << traits[a].name << " vs " << traits[b].name;
    }
  }
}

TEST(SampleMotion, WalkAndRunMovePelvisForwardMonotonically) {
  for (const char* cls : {"walk", "run"}) {
    for (int c = 0; c < 3; ++c) {
      const SkeletonSequence s = Clip(c, cls);
      for (int f = 1; f < s.num_frames(); ++f) {
        ASSERT_GT(s.at(f, 0).x(), s.at(f - 1, 0).x())
            << cls << " character " << c << " frame " << f;
      }
      EXPECT_GT(s.at(s.num_frames() - 1, 0).x() - s.at(0, 0).x(), 50.0);
      // Feet stay on or above the ground.
      for (int f = 0; f < s.num_frames(); ++f) {
        EXPECT_GT(s.at(f, Index(Joint::kRAnkle)).y(), 0.0);
      }
    }
  }
}

TEST(SampleMotion, JumpRisesThenReturns) {
  for (int c = 0; c < 3; ++c) {
    const SkeletonSequence s = Clip(c, "jump");
    const int n = s.num_frames();
    int peak = 0;
    for (int f = 0; f < n; ++f) {
      if (s.at(f, 0).y() > s.at(peak, 0).y()) peak = f;
    }
    EXPECT_GT(s.at(peak, 0).y() - s.at(0, 0).y(), 15.0) << "character " << c;
    EXPECT_GT(peak, n / 10);
    EXPECT_LT(peak, n - n / 10);
    EXPECT_NEAR(s.at(n - 1, 0).y(), s.at(0, 0).y(), 2.0);
    // In flight both feet leave the ground.
    EXPECT_GT(std::min(s.at(peak, Index(Joint::kRAnkle)).y(),
                       s.at(peak, Index(Joint::kLAnkle)).y()),
              20.0);
  }
}

TEST(SampleMotion, WaveHoldsOneWristAboveTheHead) {
  for (int c = 0; c < 3; ++c) {
    const SkeletonSequence s = Clip(c, "wave");
    int right_up = 0, left_up = 0;
    for (int f = 0; f < s.num_frames(); ++f) {
      const double head = s.at(f, Index(Joint::kHead)).y();
      right_up += s.at(f, Index(Joint::kRWrist)).y() > head;
      left_up += s.at(f, Index(Joint::kLWrist)).y() > head;
    }
    EXPECT_GT(right_up, 0.6 * s.num_frames()) << "character " << c;
    EXPECT_EQ(left_up, 0);
  }
}

TEST(SampleMotion, KickRaisesTheRightFoot) {
  for (int c = 0; c < 3; ++c) {
    const SkeletonSequence s = Clip(c, "kick");
    double top = 0;
    for (int f = 0; f < s.num_frames(); ++f) {
      top = std::max(top, s.at(f, Index(Joint::kRAnkle)).y());
    }
    EXPECT_GT(top - s.at(0, Index(Joint::kRAnkle)).y(), 30.0);
  }
}

TEST(SampleMotion, ClipsOfAPairVaryALittle) {
  const SkeletonSequence a = Clip(1, "walk", 0), b = Clip(1, "walk", 1);
  const double diff = (a.points - b.points).cwiseAbs().maxCoeff();
  EXPECT_GT(diff, 0.5);
}

TEST(SampleOptions, RejectsUnknownClassesAndBadFields) {
  SampleOptions o;
  o.motion_classes = {"walk", "moonwalk"};
  auto st = GenerateSampleLibrary(o).status();
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(st.message(), HasSubstr("moonwalk"));
  EXPECT_THAT(st.message(), HasSubstr("supported: walk, run, jump, wave, kick"));
  EXPECT_EQ(GenerateClip(SampleCharacter(0, 7), "dance", 0, SampleOptions())
                .status().code(),
            absl::StatusCode::kInvalidArgument);

  auto message = [](const SampleOptions& bad) {
    std::string e;
    EXPECT_FALSE(bad.IsValid(&e));
    return e;
  };
  std::string e;
  EXPECT_TRUE(SampleOptions().IsValid(&e)) << e;
  o = {};
  o.motion_classes = {"walk", "walk"};
  EXPECT_THAT(message(o), HasSubstr("duplicate"));
  o = {};
  o.motion_classes.clear();
  EXPECT_THAT(message(o), HasSubstr("empty"));
  o = {};
  o.num_characters = 0;
  EXPECT_THAT(message(o), HasSubstr("num_characters"));
  o = {};
  o.frames_per_clip = 1;
  EXPECT_THAT(message(o), HasSubstr("frames_per_clip"));
  o = {};
  o.fps = 0;
  EXPECT_THAT(message(o), HasSubstr("fps"));
  o = {};
  o.clips_per_pair = 0;
  EXPECT_THAT(message(o), HasSubstr("clips_per_pair"));
}

}  // namespace
}  // namespace toonstyle::sample
