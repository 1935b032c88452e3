// Tests of foot contacts and the contact-keeping root (core/skeleton/
// contacts.h) on the generated sample bodies (core/sample: cm, y up, ground
// at y = 0, walks moving along +x): planted feet of a standing pose, the
// source's own root given back, feet kept in place under a translation with
// a wider stride, no ankle below the ground, and detection by height alone.
#include "core/skeleton/contacts.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/sample/motion_generator.h"
#include "core/skeleton/bones.h"
#include "core/skeleton/joints.h"

namespace toonstyle {
namespace {

constexpr int kAnkles[2] = {Index(Joint::kRAnkle), Index(Joint::kLAnkle)};
constexpr double kFps = 30;
// Sums of a few hundred cm-sized root steps round at this level (cm).
constexpr double kRoundingCm = 1e-9;
// A planted foot that a person would not see slide: 2% of the standing
// height per second (3.4 cm/s for a 170 cm body).
constexpr double kPlantedSpeedHps = 0.02;

// A clip split as contacts.h expects it: world = root + posture.
struct WorldClip {
  Eigen::MatrixXd postures;  // #frames by 34, pelvis-relative
  Eigen::MatrixXd root;      // #frames by 2
  double height = 0;         // standing height, cm
};

WorldClip Clip(int character, const std::string& motion, int frames = 90) {
  const sample::SampleCharacterTraits c = sample::SampleCharacter(character, 7);
  sample::SampleOptions o;
  o.frames_per_clip = frames;
  o.fps = kFps;
  absl::StatusOr<SkeletonSequence> seq = sample::GenerateClip(c, motion, 0, o);
  EXPECT_TRUE(seq.ok()) << seq.status();
  WorldClip out;
  out.root = seq->points.leftCols(2);
  out.postures = seq->points;
  for (int j = 0; j < kNumJoints; ++j) out.postures.middleCols(2 * j, 2) -= out.root;
  const std::array<double, kNumBones> bones = sample::BoneLengths(c);
  BodyProportion body;
  for (int j = 1; j < kNumJoints; ++j) body.bone_length[j] = bones[j - 1];
  out.height = StandingHeight(body);
  return out;
}

double AnkleX(const Eigen::MatrixXd& p, const Eigen::MatrixXd& root, Eigen::Index t, int a) {
  return root(t, 0) + p(t, 2 * kAnkles[a]);
}
double AnkleY(const Eigen::MatrixXd& p, const Eigen::MatrixXd& root, Eigen::Index t, int a) {
  return root(t, 1) + p(t, 2 * kAnkles[a] + 1);
}

// Mean horizontal world speed (cm/s) of the ankles over the steps t-1 -> t
// at which that foot is planted in `mask` at both frames.
double PlantedSpeed(const Eigen::MatrixXd& p, const Eigen::MatrixXd& root, const ContactMask& mask) {
  double sum = 0;
  int steps = 0;
  for (int a = 0; a < 2; ++a) {
    for (Eigen::Index t = 1; t < p.rows(); ++t) {
      if (!mask(t - 1, a) || !mask(t, a)) continue;
      sum += std::abs(AnkleX(p, root, t, a) - AnkleX(p, root, t - 1, a)) * kFps;
      ++steps;
    }
  }
  return steps > 0 ? sum / steps : 0.0;
}

double LowestAnkle(const Eigen::MatrixXd& p, const Eigen::MatrixXd& root) {
  double low = std::numeric_limits<double>::infinity();
  for (Eigen::Index t = 0; t < p.rows(); ++t) {
    for (int a = 0; a < 2; ++a) low = std::min(low, AnkleY(p, root, t, a));
  }
  return low;
}

// The walk with a wider stride: pelvis-relative knee and ankle x scaled by
// `factor` about their hip (what a translation to a longer-striding style
// does to the legs).
Eigen::MatrixXd WiderLegs(const Eigen::MatrixXd& postures, double factor) {
  Eigen::MatrixXd out = postures;
  const int legs[2][3] = {{Index(Joint::kRHip), Index(Joint::kRKnee), Index(Joint::kRAnkle)},
                          {Index(Joint::kLHip), Index(Joint::kLKnee), Index(Joint::kLAnkle)}};
  for (const auto& leg : legs) {
    for (int k = 1; k < 3; ++k) {
      out.col(2 * leg[k]) = postures.col(2 * leg[0]) +
                            factor * (postures.col(2 * leg[k]) - postures.col(2 * leg[0]));
    }
  }
  return out;
}

TEST(DetectContacts, StillStandingPoseHasBothFeetPlanted) {
  for (int character = 0; character < 3; ++character) {
    // Frame 0 of the jump is the character's rest pose (the crouch starts
    // later), held for a second.
    const WorldClip jump = Clip(character, "jump");
    const Eigen::MatrixXd p = jump.postures.topRows(1).replicate(30, 1);
    const Eigen::MatrixXd root = jump.root.topRows(1).replicate(30, 1);
    const ContactMask mask = DetectContacts(p, root, kFps, jump.height);
    ASSERT_EQ(mask.rows(), 30);
    EXPECT_TRUE(mask.all()) << "character " << character << ": " << mask.count() << " of 60";
    EXPECT_DOUBLE_EQ(GroundLevel(p, root),
                     std::min(AnkleY(p, root, 0, 0), AnkleY(p, root, 0, 1)));
  }
}

TEST(DetectContacts, JumpHasNoContactInFlightAndBothFeetBeforeIt) {
  const WorldClip jump = Clip(1, "jump");
  const ContactMask mask = DetectContacts(jump.postures, jump.root, kFps, jump.height);
  const double ground = GroundLevel(jump.postures, jump.root);
  EXPECT_TRUE(mask(0, 0) && mask(0, 1));
  int flight = 0;
  for (Eigen::Index t = 0; t < mask.rows(); ++t) {
    const double low = std::min(AnkleY(jump.postures, jump.root, t, 0), AnkleY(jump.postures, jump.root, t, 1));
    if (low > ground + 0.1 * jump.height) {
      ++flight;
      EXPECT_FALSE(mask(t, 0) || mask(t, 1)) << "frame " << t;
    }
  }
  EXPECT_GT(flight, 5) << "the sample jump should leave the ground";
}

TEST(DetectContacts, SlidingFootIsOnTheGroundWithoutTheSpeedTest) {
  const WorldClip jump = Clip(0, "jump");
  Eigen::MatrixXd p = jump.postures.topRows(1).replicate(30, 1);
  const Eigen::MatrixXd root = jump.root.topRows(1).replicate(30, 1);
  // The right ankle slides forward at one standing height per second, on
  // the ground (2.5 times the speed tolerance).
  for (int t = 0; t < 30; ++t) p(t, 2 * kAnkles[0]) += jump.height * t / kFps;
  const ContactMask by_speed = DetectContacts(p, root, kFps, jump.height, /*use_speed=*/true);
  const ContactMask by_height = DetectContacts(p, root, kFps, jump.height, /*use_speed=*/false);
  EXPECT_EQ(by_speed.col(0).count(), 0);
  EXPECT_TRUE(by_speed.col(1).all());
  EXPECT_TRUE(by_height.all());
}

TEST(GroundLevel, AFewSunkFramesDoNotMoveTheGround) {
  const WorldClip walk = Clip(2, "walk");
  const double ground = GroundLevel(walk.postures, walk.root);
  Eigen::MatrixXd p = walk.postures;
  // Two frames of 90 (under the 5% quantile) with a foot 20 cm underground.
  for (int t : {10, 50}) p(t, 2 * kAnkles[0] + 1) = -walk.root(t, 1) - 13;
  // A quantile moves by the spread of the lowest frames, a minimum by the
  // whole 20 cm.
  EXPECT_NEAR(GroundLevel(p, walk.root), ground, 0.01 * walk.height);
  ContactOptions minimum;
  minimum.ground_quantile = 0;
  EXPECT_NEAR(GroundLevel(p, walk.root, minimum), -13, 1e-9);
  // The sample's planted ankle key point is a few cm above the floor (y = 0).
  EXPECT_GT(ground, 0);
  EXPECT_LT(ground, 0.1 * walk.height);
}

// Given its own postures, the source's root comes back, except that it may
// depart by as much as the source's own planted feet slide (a root that
// keeps them in place).
TEST(KeepContactsRoot, SourcePosturesGiveBackTheSourceRootUpToItsOwnFootSliding) {
  for (int character = 0; character < 3; ++character) {
    for (const char* motion : {"walk", "run", "jump", "wave", "kick"}) {
      SCOPED_TRACE(std::string(motion) + " of character " + std::to_string(character));
      const WorldClip c = Clip(character, motion);
      const Eigen::MatrixXd root = KeepContactsRoot(c.postures, c.postures, c.root, kFps, c.height);
      ASSERT_EQ(root.rows(), c.root.rows());
      ASSERT_EQ(root.cols(), 2);
      const ContactMask mask = DetectContacts(c.postures, c.root, kFps, c.height);
      const double ground = GroundLevel(c.postures, c.root);
      EXPECT_EQ(root(0, 0), c.root(0, 0));
      double slide = 0;  // accumulated world slide of the source's planted feet
      for (Eigen::Index t = 0; t < root.rows(); ++t) {
        if (t > 0) {
          double step = 0;
          for (int a = 0; a < 2; ++a) {
            if (mask(t - 1, a) && mask(t, a))
              step = std::max(step, std::abs(AnkleX(c.postures, c.root, t, a) - AnkleX(c.postures, c.root, t - 1, a)));
          }
          slide += step;
        }
        ASSERT_LE(std::abs(root(t, 0) - c.root(t, 0)), slide + kRoundingCm) << "frame " << t;
        // Vertically the source's root, lifted only where its lowest ankle is
        // under the ground level (a 5% quantile).
        const double low = std::min(AnkleY(c.postures, c.root, t, 0), AnkleY(c.postures, c.root, t, 1));
        ASSERT_NEAR(root(t, 1), c.root(t, 1) + std::max(0.0, ground - low), kRoundingCm) << "frame " << t;
      }
      // Detection lets a planted foot slide at most speed_tolerance heights
      // per second, so the root departs no faster.
      EXPECT_LE(slide, ContactOptions().speed_tolerance * c.height * (root.rows() - 1) / kFps);
    }
  }
}

// The sample walk re-rooted so that its stance foot (the lower ankle) does
// not move over the ground: a source whose planted feet are really planted.
WorldClip PlantedWalk(int character) {
  WorldClip walk = Clip(character, "walk", 120);
  for (Eigen::Index t = 1; t < walk.root.rows(); ++t) {
    const int a = walk.postures(t - 1, 2 * kAnkles[0] + 1) <= walk.postures(t - 1, 2 * kAnkles[1] + 1) ? 0 : 1;
    walk.root(t, 0) = walk.root(t - 1, 0) -
                      (walk.postures(t, 2 * kAnkles[a]) - walk.postures(t - 1, 2 * kAnkles[a]));
  }
  return walk;
}

TEST(KeepContactsRoot, WiderStrideKeepsThePlantedFeetInPlace) {
  for (int character = 0; character < 3; ++character) {
    SCOPED_TRACE("character " + std::to_string(character));
    const WorldClip walk = PlantedWalk(character);
    const Eigen::MatrixXd wide = WiderLegs(walk.postures, 1.4);
    const ContactMask mask = DetectContacts(walk.postures, walk.root, kFps, walk.height);
    ASSERT_GT(mask.count(), 60) << "the walk should plant its feet";
    const double own = PlantedSpeed(walk.postures, walk.root, mask);
    ASSERT_LT(own, 0.05 * walk.height) << "the fixture's stance feet should hardly slide";
    const Eigen::MatrixXd root = KeepContactsRoot(wide, walk.postures, walk.root, kFps, walk.height);
    const double with_source_root = PlantedSpeed(wide, walk.root, mask);
    const double with_kept_root = PlantedSpeed(wide, root, mask);
    // With the source's root the wider swing drags the planted foot along
    // (40% of its pelvis-relative motion); with the returned root it slides
    // no more than the source's own foot, up to an invisible speed.
    EXPECT_GT(with_source_root, 0.1 * walk.height) << "the scenario should skate";
    EXPECT_LT(with_kept_root, 0.5 * with_source_root);
    EXPECT_LT(with_kept_root, own + kPlantedSpeedHps * walk.height)
        << "source root: " << with_source_root << " cm/s, source's own: " << own << " cm/s";
    // The walk still moves forward, farther with the longer stride.
    const Eigen::Index last = root.rows() - 1;
    EXPECT_GT(root(last, 0) - root(0, 0), walk.root(last, 0) - walk.root(0, 0));
  }
}

TEST(KeepContactsRoot, NoAnkleBelowTheSourceGround) {
  for (int character = 0; character < 3; ++character) {
    SCOPED_TRACE("character " + std::to_string(character));
    // A wider walk, and a jump whose legs reach 30% of the standing height
    // deeper on the frames without contact (a stronger push-off).
    const WorldClip walk = Clip(character, "walk");
    const WorldClip jump = Clip(character, "jump");
    const ContactMask jump_mask = DetectContacts(jump.postures, jump.root, kFps, jump.height);
    Eigen::MatrixXd deep = jump.postures;
    int airborne = 0;
    for (Eigen::Index t = 0; t < deep.rows(); ++t) {
      if (jump_mask(t, 0) || jump_mask(t, 1)) continue;
      ++airborne;
      for (int a = 0; a < 2; ++a) deep(t, 2 * kAnkles[a] + 1) -= 0.3 * jump.height;
    }
    ASSERT_GT(airborne, 5);
    const struct {
      const char* name;
      const WorldClip& source;
      Eigen::MatrixXd postures;
    } cases[] = {{"wide walk", walk, WiderLegs(walk.postures, 1.4)},
                 {"deep jump", jump, deep},
                 {"same walk", walk, walk.postures}};
    for (const auto& c : cases) {
      SCOPED_TRACE(c.name);
      const Eigen::MatrixXd root = KeepContactsRoot(c.postures, c.source.postures, c.source.root, kFps, c.source.height);
      const double ground = GroundLevel(c.source.postures, c.source.root);
      EXPECT_GE(LowestAnkle(c.postures, root), ground - kRoundingCm);
    }
    // The deeper legs made the jump higher, not the feet sink: the pelvis
    // rose on the airborne frames.
    const Eigen::MatrixXd root = KeepContactsRoot(deep, jump.postures, jump.root, kFps, jump.height);
    double rise = 0;
    for (Eigen::Index t = 0; t < deep.rows(); ++t) rise = std::max(rise, root(t, 1) - jump.root(t, 1));
    EXPECT_GT(rise, 0.2 * jump.height);
  }
}

}  // namespace
}  // namespace toonstyle
