// The "interpolate" tracker: key points of a clip from its keyframe
// annotations alone, linearly in time (no image is looked at). It is the
// floor every image-based tracker must beat, and what the lk tracker falls
// back to where both of its directions have lost a point.
//
// Each key point is interpolated on its own between the keyframes where it
// is annotated (a keyframe may leave a point NaN, e.g. an occluded wrist).
// Before the first and after the last such keyframe the point holds its
// value; a point annotated nowhere stays missing (NaN, confidence 0).
// Confidence is 1 wherever a point is known.
//
// Thread-safety: pure functions and an immutable class; safe from any thread.
#pragma once

#include <string_view>

#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"
#include "core/tracking/annotations.h"
#include "core/tracking/tracker.h"

namespace toonstyle::tracking {

// Interpolates `annotations` over frames 0..num_frames-1.
//
// Inputs:
//   annotations  valid for num_frames (ValidateAnnotations)
//   num_frames   > 0
//   progress     may be null; called per frame with stage "interpolate"
// Output: a kImage sequence ("px"), points #num_frames by 34 and confidence
// #num_frames by 17. InvalidArgument for bad annotations, Cancelled.
absl::StatusOr<SkeletonSequence> InterpolateKeyframes(const Annotations& annotations,
                                                      int num_frames,
                                                      const TrackProgress& progress = nullptr);

class InterpolateTracker final : public Tracker {
 public:
  std::string_view name() const override { return "interpolate"; }
  // Only the clip's frame count, size and fps are used.
  absl::StatusOr<TrackResult> Track(const Clip& clip, const Annotations& annotations,
                                    const TrackProgress& progress = nullptr) const override;
};

}  // namespace toonstyle::tracking
