#include "core/sample/characters.h"

#include "absl/strings/str_format.h"
#include "core/sample/rng.h"

namespace toonstyle::sample {
namespace {

// Bouncy: small and springy, big head, fast, large movements.
SampleCharacterTraits Bouncy() {
  SampleCharacterTraits c;
  c.name = "bouncy";
  c.thigh = 37; c.shin = 35; c.spine = 19; c.chest = 21; c.neck = 8;
  c.head = 17; c.upper_arm = 25; c.forearm = 22; c.hip_offset = 6;
  c.shoulder_offset = 7;
  c.lean = 0.03; c.slouch = 0; c.head_tilt = -0.06; c.arm_rest = 0.1;
  c.arm_swing = 1.5; c.knee_lift = 1.5; c.stride = 1.1; c.jump_height = 1.5;
  c.bounce = 2.2; c.tempo = 1.3;
  return c;
}

// Slouch: big torso and long arms, bent forward, head hanging, slow and small.
SampleCharacterTraits Slouch() {
  SampleCharacterTraits c;
  c.name = "slouch";
  c.thigh = 43; c.shin = 41; c.spine = 27; c.chest = 29; c.neck = 11;
  c.head = 14; c.upper_arm = 33; c.forearm = 30; c.hip_offset = 7.5;
  c.shoulder_offset = 9;
  c.lean = 0.18; c.slouch = 0.3; c.head_tilt = 0.2; c.arm_rest = 0.18;
  c.arm_swing = 0.6; c.knee_lift = 0.7; c.stride = 0.8; c.jump_height = 0.6;
  c.bounce = 0.5; c.tempo = 0.75;
  return c;
}

// Stiff: long legs and short arms, upright (slightly back), barely swinging.
SampleCharacterTraits Stiff() {
  SampleCharacterTraits c;
  c.name = "stiff";
  c.thigh = 51; c.shin = 49; c.spine = 21; c.chest = 23; c.neck = 12;
  c.head = 13; c.upper_arm = 24; c.forearm = 20; c.hip_offset = 7;
  c.shoulder_offset = 8;
  c.lean = -0.05; c.slouch = -0.03; c.head_tilt = -0.02; c.arm_rest = 0.02;
  c.arm_swing = 0.35; c.knee_lift = 0.45; c.stride = 0.9; c.jump_height = 0.8;
  c.bounce = 0.3; c.tempo = 1.0;
  return c;
}

constexpr const char* kGeneratedNames[] = {
    "lanky", "stocky", "wobbly", "brisk",  "sleepy",
    "perky", "proud",  "shy",    "clumsy", "nimble"};

SampleCharacterTraits Generated(int index, uint64_t seed) {
  internal::Rng rng(seed, 0xC4A2ull, static_cast<uint64_t>(index));
  SampleCharacterTraits c;
  const int k = index - static_cast<int>(kPresetCharacterNames.size());
  c.name = k < static_cast<int>(std::size(kGeneratedNames))
               ? kGeneratedNames[k]
               : absl::StrFormat("char%d", index);
  // Proportions scale as a body (height) times per-segment variation.
  const double body = rng.Uniform(0.85, 1.15);
  c.thigh = body * rng.Uniform(36, 52);
  c.shin = c.thigh * rng.Uniform(0.9, 1.0);
  c.spine = body * rng.Uniform(18, 28);
  c.chest = c.spine * rng.Uniform(1.0, 1.15);
  c.neck = body * rng.Uniform(8, 12);
  c.head = body * rng.Uniform(12, 18);
  c.upper_arm = body * rng.Uniform(23, 34);
  c.forearm = c.upper_arm * rng.Uniform(0.82, 0.95);
  c.hip_offset = body * rng.Uniform(5.5, 8);
  c.shoulder_offset = body * rng.Uniform(6.5, 9.5);
  c.lean = rng.Uniform(-0.06, 0.2);
  c.slouch = rng.Uniform(-0.04, 0.3);
  c.head_tilt = rng.Uniform(-0.1, 0.3);
  c.arm_rest = rng.Uniform(0.0, 0.18);
  c.arm_swing = rng.Uniform(0.35, 1.5);
  c.knee_lift = rng.Uniform(0.45, 1.5);
  c.stride = rng.Uniform(0.8, 1.15);
  c.jump_height = rng.Uniform(0.6, 1.5);
  c.bounce = rng.Uniform(0.3, 2.2);
  c.tempo = rng.Uniform(0.75, 1.3);
  return c;
}

}  // namespace

SampleCharacterTraits SampleCharacter(int index, uint64_t seed) {
  switch (index) {
    case 0: return Bouncy();
    case 1: return Slouch();
    case 2: return Stiff();
    default: return Generated(index, seed);
  }
}

std::vector<SampleCharacterTraits> SampleCharacters(int n, uint64_t seed) {
  std::vector<SampleCharacterTraits> out;
  for (int i = 0; i < n; ++i) out.push_back(SampleCharacter(i, seed));
  return out;
}

std::array<double, kNumBones> BoneLengths(const SampleCharacterTraits& c) {
  std::array<double, kNumJoints> by_joint{};
  by_joint[Index(Joint::kRHip)] = c.hip_offset;
  by_joint[Index(Joint::kLHip)] = c.hip_offset;
  by_joint[Index(Joint::kRKnee)] = c.thigh;
  by_joint[Index(Joint::kLKnee)] = c.thigh;
  by_joint[Index(Joint::kRAnkle)] = c.shin;
  by_joint[Index(Joint::kLAnkle)] = c.shin;
  by_joint[Index(Joint::kSpine)] = c.spine;
  by_joint[Index(Joint::kThorax)] = c.chest;
  by_joint[Index(Joint::kNeck)] = c.neck;
  // The generator keeps neck and head collinear, so whichever joint is the
  // head's parent the distance is fixed.
  by_joint[Index(Joint::kHead)] =
      kJointParents[Index(Joint::kHead)] == Index(Joint::kNeck)
          ? c.head
          : c.neck + c.head;
  by_joint[Index(Joint::kLShoulder)] = c.shoulder_offset;
  by_joint[Index(Joint::kRShoulder)] = c.shoulder_offset;
  by_joint[Index(Joint::kLElbow)] = c.upper_arm;
  by_joint[Index(Joint::kRElbow)] = c.upper_arm;
  by_joint[Index(Joint::kLWrist)] = c.forearm;
  by_joint[Index(Joint::kRWrist)] = c.forearm;
  std::array<double, kNumBones> out{};
  for (int j = 1; j < kNumJoints; ++j) out[j - 1] = by_joint[j];
  return out;
}

}  // namespace toonstyle::sample
