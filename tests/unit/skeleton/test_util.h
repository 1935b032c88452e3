// Seeded random sequences and poses shared by the skeleton unit tests.
//
// Thread-safety: pure functions of their arguments; safe from any thread.
#pragma once

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "core/skeleton/sequence.h"
#include "core/skeleton/unify.h"

namespace toonstyle::testing {

// A random body: every bone in [0.5, 2] times `unit`.
inline BodyProportion RandomProportion(std::mt19937* rng, double unit) {
  std::uniform_real_distribution<double> u(0.5, 2.0);
  BodyProportion p;
  for (int j = 1; j < kNumJoints; ++j) p.bone_length[j] = unit * u(*rng);
  return p;
}

// Frames posed along the tree: bone j has a random direction and a length of
// body.bone_length[j] times a foreshortening factor in [0.3, 1]. Each point is
// missing with probability `missing` (its subtree stays present in the input).
inline SkeletonSequence RandomPoses(std::mt19937* rng,
                                    const BodyProportion& body, int frames,
                                    CoordinateSpace space,
                                    double missing = 0.0) {
  std::uniform_real_distribution<double> angle(0, 2 * std::numbers::pi),
      shrink(0.3, 1.0), root(-500, 500), conf(0.05, 1.0), u01(0, 1);
  SkeletonSequence seq;
  seq.space = space;
  seq.unit = space == CoordinateSpace::kImage ? "px" : "cm";
  seq.fps = 24;
  seq.character = "random";
  seq.Resize(frames);
  for (int f = 0; f < frames; ++f) {
    seq.set(f, 0, {root(*rng), root(*rng)});
    for (int j = 1; j < kNumJoints; ++j) {
      const double a = angle(*rng), l = body.bone_length[j] * shrink(*rng);
      seq.set(f, j,
              seq.at(f, kJointParents[j]) +
                  l * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
    for (int j = 0; j < kNumJoints; ++j) seq.confidence(f, j) = conf(*rng);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (u01(*rng) < missing) {
        seq.set(f, j, {nan, nan});
        seq.confidence(f, j) = 0;
      }
    }
  }
  return seq;
}

}  // namespace toonstyle::testing
