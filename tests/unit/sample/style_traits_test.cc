// The characters must differ in ways a style model can pick up: tempo,
// amplitude, jump height and posture measured from the generated points,
// not read back from the traits.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "core/sample/motion_generator.h"

namespace toonstyle::sample {
namespace {

constexpr int kBouncy = 0, kSlouch = 1, kStiff = 2;

SkeletonSequence Clip(int character, const std::string& cls, int frames) {
  SampleOptions o;
  o.frames_per_clip = frames;
  auto s = GenerateClip(SampleCharacter(character, o.seed), cls, 0, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *s : SkeletonSequence{};
}

// Gait cycles per second from the sign changes of the ankle separation
// (two per cycle).
double GaitFrequency(const SkeletonSequence& s) {
  int changes = 0;
  double prev = 0;
  for (int f = 0; f < s.num_frames(); ++f) {
    const double d = s.at(f, Index(Joint::kRAnkle)).x() -
                     s.at(f, Index(Joint::kLAnkle)).x();
    if (f > 0 && (d > 0) != (prev > 0)) ++changes;
    prev = d;
  }
  return changes / 2.0 / ((s.num_frames() - 1) / s.fps);
}

// Range of the wrist's forward offset from the shoulder, in arm lengths.
double ArmSwing(const SkeletonSequence& s) {
  double lo = 1e9, hi = -1e9;
  const int sh = Index(Joint::kRShoulder), el = Index(Joint::kRElbow),
            wr = Index(Joint::kRWrist);
  const double arm = (s.at(0, el) - s.at(0, sh)).norm() +
                     (s.at(0, wr) - s.at(0, el)).norm();
  for (int f = 0; f < s.num_frames(); ++f) {
    const double dx = s.at(f, wr).x() - s.at(f, sh).x();
    lo = std::min(lo, dx);
    hi = std::max(hi, dx);
  }
  return (hi - lo) / arm;
}

double JumpHeight(const SkeletonSequence& s) {
  double top = -1e9;
  for (int f = 0; f < s.num_frames(); ++f) top = std::max(top, s.at(f, 0).y());
  return top - s.at(0, 0).y();
}

// Mean forward offset of the neck from the pelvis over trunk length: lean
// plus slouch, independent of the character's size.
double ForwardLean(const SkeletonSequence& s) {
  double sum = 0;
  for (int f = 0; f < s.num_frames(); ++f) {
    const Eigen::Vector2d d = s.at(f, Index(Joint::kNeck)) - s.at(f, 0);
    sum += d.x() / d.norm();
  }
  return sum / s.num_frames();
}

TEST(SampleStyle, TempoDiffersMeasurablyBetweenCharacters) {
  const double bouncy = GaitFrequency(Clip(kBouncy, "walk", 300));
  const double stiff = GaitFrequency(Clip(kStiff, "walk", 300));
  const double slouch = GaitFrequency(Clip(kSlouch, "walk", 300));
  EXPECT_GT(bouncy, 1.15 * stiff);
  EXPECT_GT(stiff, 1.15 * slouch);
  // Running is a faster cycle than walking for the same character.
  EXPECT_GT(GaitFrequency(Clip(kStiff, "run", 300)), 1.3 * stiff);
}

TEST(SampleStyle, ArmSwingAndJumpHeightDifferBetweenCharacters) {
  EXPECT_GT(ArmSwing(Clip(kBouncy, "walk", 120)),
            2.0 * ArmSwing(Clip(kStiff, "walk", 120)));
  const double bouncy = JumpHeight(Clip(kBouncy, "jump", 90));
  const double stiff = JumpHeight(Clip(kStiff, "jump", 90));
  const double slouch = JumpHeight(Clip(kSlouch, "jump", 90));
  EXPECT_GT(bouncy, 1.3 * stiff);
  EXPECT_GT(stiff, 1.1 * slouch);
}

TEST(SampleStyle, SlouchLeansForwardMoreThanStiff) {
  for (const char* cls : {"walk", "wave"}) {
    EXPECT_GT(ForwardLean(Clip(kSlouch, cls, 90)),
              ForwardLean(Clip(kStiff, cls, 90)) + 0.15)
        << cls;
  }
}

TEST(SampleStyle, PresetsAreFixedAndMoreCharactersAreGeneratedUniquely) {
  EXPECT_EQ(SampleCharacter(0, 1).name, "bouncy");
  EXPECT_EQ(SampleCharacter(1, 2).name, "slouch");
  EXPECT_EQ(SampleCharacter(2, 3).name, "stiff");
  EXPECT_EQ(SampleCharacter(1, 1).thigh, SampleCharacter(1, 99).thigh);
  // Generated characters depend on the seed.
  EXPECT_NE(SampleCharacter(5, 1).thigh, SampleCharacter(5, 2).thigh);
  const auto many = SampleCharacters(20, 7);
  std::set<std::string> names;
  for (const auto& c : many) {
    names.insert(c.name);
    for (double len : BoneLengths(c)) EXPECT_GT(len, 1.0) << c.name;
  }
  EXPECT_EQ(names.size(), 20u);
}

}  // namespace
}  // namespace toonstyle::sample
