// Test helper: a small stick figure sequence for renderer tests.
#pragma once

#include "core/skeleton/sequence.h"

namespace toonstyle::testing {

// A standing figure (world space) that slides right by `step` per frame.
inline SkeletonSequence SlidingFigure(int frames, double step) {
  SkeletonSequence s;
  s.space = CoordinateSpace::kWorld;
  s.points.resize(frames, kFeatureDim);
  s.confidence = Eigen::MatrixXd::Ones(frames, kNumJoints);
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      s.points(f, 2 * j) = f * step + (j % 3) * 5.0;
      s.points(f, 2 * j + 1) = j * 6.0;
    }
  }
  return s;
}

}  // namespace toonstyle::testing
