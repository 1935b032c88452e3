// Procedural sample motions: the project's own training data.
//
// GenerateSampleLibrary() makes clips of every (character, motion class)
// pair, so that the whole pipeline (unification, NNSF training, style
// translation; nnsf.md sections 1-5) can run without any external data. Each
// clip is a planar (side view, slightly oblique so left and right do not
// coincide) kinematic chain driven by joint angles over time; positions come
// from forward kinematics with the pelvis translated (walking and running
// move forward along +x, jumping goes up). Because only angles move, every
// bone keeps exactly its character's length in every frame.
//
// Supported motion classes (kSupportedMotionClasses):
//   walk  a gait cycle, arms swinging opposite to the legs;
//   run   a faster cycle with bent arms, more knee lift and a flight bob;
//   jump  stand, crouch, take-off, flight, landing, recover (one jump);
//   wave  the right (front) arm raised and waving, the left arm at rest;
//   kick  the right leg kicks forward and returns, arms out for balance.
// Style (characters.h) enters as posture offsets, amplitude and tempo
// multipliers and bone lengths; clips of the same pair differ slightly in
// phase, amplitude, tempo and a smooth seeded angle noise.
//
// Output: space kWorld (y up, x forward), unit "cm", ground at y = 0,
// `points` #frames by 34 in joints.h order, `confidence` #frames by 17 of 1.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/sample/characters.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::sample {

inline constexpr std::array<std::string_view, 5> kSupportedMotionClasses = {
    "walk", "run", "jump", "wave", "kick"};

struct SampleOptions {
  // Number of characters, 1..64 (the first three are fixed presets).
  int num_characters = 3;
  // Motion classes to generate, each one of kSupportedMotionClasses, no
  // duplicates.
  std::vector<std::string> motion_classes = {"walk", "jump", "wave"};
  // Clips per (character, class) pair, 1..100.
  int clips_per_pair = 2;
  // Frames in each clip, 2..100000.
  int frames_per_clip = 90;
  // Frame rate of the clips, in (0, 240].
  double fps = 30;
  // Seed of the clip variations and of generated characters (index >= 3).
  uint64_t seed = 7;

  // True when every field is in range; otherwise fills *error (if non-null).
  bool IsValid(std::string* error) const;
};

// One clip of `character` doing `motion_class`; `clip_index` selects the
// seeded variation. InvalidArgument for an unknown class or bad options.
absl::StatusOr<SkeletonSequence> GenerateClip(
    const SampleCharacterTraits& character, std::string_view motion_class,
    int clip_index, const SampleOptions& options);

// Every (character, class) pair, clips_per_pair clips each, ordered by
// character, then class (in options order), then clip. Characters are
// SampleCharacters(options.num_characters, options.seed).
absl::StatusOr<std::vector<SkeletonSequence>> GenerateSampleLibrary(
    const SampleOptions& options);

}  // namespace toonstyle::sample
