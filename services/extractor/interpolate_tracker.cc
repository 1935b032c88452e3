#include "services/extractor/interpolate_tracker.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"

namespace toonstyle::service {

std::vector<std::string> KnownTrackers() { return {"interpolate"}; }

absl::StatusOr<SkeletonSequence> InterpolateKeyframes(
    const KeyframeMap& keys, int num_frames, const TrackProgress& progress) {
  if (num_frames <= 0) {
    return absl::InvalidArgumentError("the clip has no frames");
  }
  if (keys.empty()) {
    return absl::InvalidArgumentError(
        "no keyframe annotation: the interpolate tracker needs at least one");
  }
  for (const auto& [index, row] : keys) {
    if (index < 0 || index >= num_frames) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "keyframe %d is outside the clip's frames [0, %d)", index,
          num_frames));
    }
    if (row.size() != kFeatureDim) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "keyframe %d has %d values; expected 34", index, row.size()));
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SkeletonSequence seq;
  seq.space = CoordinateSpace::kImage;
  seq.unit = "px";
  seq.points = Eigen::MatrixXd::Constant(num_frames, kFeatureDim, nan);
  seq.confidence = Eigen::MatrixXd::Zero(num_frames, kNumJoints);

  // For each joint, the keyframes where it is annotated, in time order.
  std::vector<std::vector<std::pair<int, Eigen::Vector2d>>> known(kNumJoints);
  for (const auto& [index, row] : keys) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector2d p(row(2 * j), row(2 * j + 1));
      if (std::isfinite(p.x()) && std::isfinite(p.y())) {
        known[j].emplace_back(index, p);
      }
    }
  }
  std::vector<size_t> next(kNumJoints, 0);  // first known key with index > f
  for (int f = 0; f < num_frames; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const auto& k = known[j];
      if (k.empty()) continue;
      size_t& n = next[j];
      while (n < k.size() && k[n].first <= f) ++n;
      Eigen::Vector2d p;
      if (n == 0) {
        p = k.front().second;  // before the first keyframe: hold
      } else if (n == k.size()) {
        p = k.back().second;   // at or after the last keyframe: hold
      } else {
        const auto& [f0, p0] = k[n - 1];
        const auto& [f1, p1] = k[n];
        const double t = static_cast<double>(f - f0) / (f1 - f0);
        p = (1.0 - t) * p0 + t * p1;
      }
      seq.set(f, j, p);
      seq.confidence(f, j) = 1.0;
    }
    if (progress && !progress(f + 1, num_frames)) {
      return absl::CancelledError(
          absl::StrFormat("tracking cancelled at frame %d", f));
    }
  }
  return seq;
}

}  // namespace toonstyle::service
