// The characters of the procedural sample library: body proportions,
// posture, motion amplitude and tempo, per character.
//
// NNSF (nnsf.md) separates motion content from a character's style; the
// traits below are the knobs a style is made of, chosen so each one shows up
// in the 34-number postures: proportions (bone lengths, removed again by the
// Eq. (4) unification, so a model that still tells characters apart must be
// using the rest), posture (constant angle offsets), amplitude (angle ranges,
// jump height) and tempo (cycle frequency).
//
// The first three characters are fixed presets ("bouncy", "slouch",
// "stiff"); further ones are drawn from a seeded generator.
//
// Thread-safety: pure functions on values; safe from any thread.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/skeleton/joints.h"

namespace toonstyle::sample {

struct SampleCharacterTraits {
  std::string name;
  // --- Proportions, centimetres (planar side view). ---
  double thigh = 44;       // hip to knee
  double shin = 42;        // knee to ankle
  double spine = 22;       // pelvis to spine
  double chest = 24;       // spine to thorax
  double neck = 10;        // thorax to neck
  double head = 14;        // neck to head key point
  double upper_arm = 29;   // shoulder to elbow
  double forearm = 26;     // elbow to wrist
  double hip_offset = 7;   // pelvis to each hip (fixed oblique offset)
  double shoulder_offset = 8;  // thorax to each shoulder (oblique offset)
  // --- Posture, radians (positive = forward, toward +x). ---
  double lean = 0;         // whole trunk tilt about the pelvis
  double slouch = 0;       // extra chest/shoulder bend on top of lean
  double head_tilt = 0;    // head tilt relative to the neck
  double arm_rest = 0.08;  // resting shoulder angle (arms hang slightly fwd)
  // --- Amplitude, multipliers of the motion's base range. ---
  double arm_swing = 1;    // arm swing / wave range
  double knee_lift = 1;    // knee flexion in swing / kick height
  double stride = 1;       // hip swing range
  double jump_height = 1;  // flight apex
  double bounce = 1;       // vertical pelvis bob
  // --- Tempo, multiplier of the motion's base cycle frequency. ---
  double tempo = 1;
};

// Names of the fixed presets, in order.
inline constexpr std::array<const char*, 3> kPresetCharacterNames = {
    "bouncy", "slouch", "stiff"};

// Traits of character `index` (0-based). Indices 0..2 are the presets and do
// not depend on `seed`; later ones are drawn from (seed, index) and named
// from a fixed list ("lanky", "stocky", ...) then "char<index>".
SampleCharacterTraits SampleCharacter(int index, uint64_t seed);

// Characters 0..n-1.
std::vector<SampleCharacterTraits> SampleCharacters(int n, uint64_t seed);

// Bone lengths in centimetres: entry j-1 is the bone from joint j to its
// parent (joints.h: bone b joins joint b to its parent, b = 1..16). These are
// exactly the distances the generator's forward kinematics keeps.
std::array<double, kNumBones> BoneLengths(const SampleCharacterTraits& c);

}  // namespace toonstyle::sample
