#include "core/tracking/interpolate_tracker.h"

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "absl/strings/str_format.h"

namespace toonstyle::tracking {

absl::StatusOr<SkeletonSequence> InterpolateKeyframes(const Annotations& annotations,
                                                      int num_frames,
                                                      const TrackProgress& progress) {
  if (num_frames <= 0) return absl::InvalidArgumentError("the clip has no frames");
  if (auto st = ValidateAnnotations(annotations, num_frames); !st.ok()) return st;

  SkeletonSequence seq;
  seq.space = CoordinateSpace::kImage;
  seq.unit = "px";
  seq.Resize(num_frames);

  // Per key point, the keyframes where it is annotated, in time order.
  std::vector<std::vector<std::pair<int, Eigen::Vector2d>>> known(kNumJoints);
  for (const Keyframe& k : annotations.keyframes) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector2d p = k.points.row(j).transpose();
      if (std::isfinite(p.x()) && std::isfinite(p.y())) known[j].emplace_back(k.frame, p);
    }
  }
  std::vector<size_t> next(kNumJoints, 0);  // first known key with frame > f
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
        p = k.back().second;  // at or after the last keyframe: hold
      } else {
        const auto& [f0, p0] = k[n - 1];
        const auto& [f1, p1] = k[n];
        const double t = static_cast<double>(f - f0) / (f1 - f0);
        p = (1.0 - t) * p0 + t * p1;
      }
      seq.set(f, j, p);
      seq.confidence(f, j) = 1.0;
    }
    if (progress && !progress(f + 1, num_frames, "interpolate")) {
      return absl::CancelledError(absl::StrFormat("tracking cancelled at frame %d", f));
    }
  }
  return seq;
}

absl::StatusOr<TrackResult> InterpolateTracker::Track(const Clip& clip,
                                                      const Annotations& annotations,
                                                      const TrackProgress& progress) const {
  if (auto st = ValidateClip(clip); !st.ok()) return st;
  auto seq = InterpolateKeyframes(annotations, static_cast<int>(clip.frames.size()), progress);
  if (!seq.ok()) return seq.status();
  seq->fps = clip.fps;
  seq->image_width = clip.frames.front().cols;
  seq->image_height = clip.frames.front().rows;
  TrackResult result;
  result.sequence = std::move(*seq);
  return result;
}

}  // namespace toonstyle::tracking
