// The "interpolate" tracker: key points of a clip from a few annotated
// keyframes, the baseline that later trackers (the paper's contour tracker,
// Lucas-Kanade) are measured against.
//
// Each joint is interpolated on its own, linearly in time between the
// keyframes where that joint is annotated (a keyframe may leave a joint NaN,
// e.g. an occluded wrist). Before the first and after the last such keyframe
// the joint holds its value; a joint annotated nowhere stays missing (NaN,
// confidence 0). Frame rows are #frames by 34 in image pixels.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::service {

// Keyframe index -> 1 by 34 row of image positions (NaN pairs = missing).
using KeyframeMap = std::map<int, Eigen::RowVectorXd>;

// Called after each frame with (done, total); returning false cancels.
using TrackProgress = std::function<bool(int done, int total)>;

// The tracker names this version knows (for error messages).
std::vector<std::string> KnownTrackers();

// Interpolates `keys` over frames 0..num_frames-1. InvalidArgument when
// there is no keyframe, a key is out of range or a row is not 34 values;
// CancelledError when `progress` returns false. Result: points #frames by 34
// and confidence #frames by 17 (1 where a point is known, 0 where missing).
absl::StatusOr<SkeletonSequence> InterpolateKeyframes(
    const KeyframeMap& keys, int num_frames,
    const TrackProgress& progress = nullptr);

}  // namespace toonstyle::service
