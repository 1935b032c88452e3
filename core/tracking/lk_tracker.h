// The "lk" tracker: pyramidal Lucas-Kanade point tracking of the 17 key
// points from the keyframes (Bouguet 2000, "Pyramidal implementation of the
// Lucas Kanade feature tracker", as cv::calcOpticalFlowPyrLK). It is the
// baseline of issue 9: what a user would reach for in OpenCV, measured
// against the contour tracker with the same keyframes.
//
// Between two keyframes a and b where a key point is annotated, the point is
// tracked forward frame by frame from a and backward from b, and the two
// tracks are blended with temporal weights (b - f) / (b - a) and
// (f - a) / (b - a), each times its direction's confidence. Every step is
// checked forward-backward (Kalal et al. 2010): the tracked point is tracked
// back to the previous frame, and the distance to where it started is the
// step's error. A direction's confidence is exp(-sum of its step errors /
// fb_confidence_scale); a step whose error exceeds max_fb_error (or that LK
// itself gives up on, or that leaves the image) loses the point for that
// direction, which then holds its last position with weight 0. Where both
// directions have lost the point the keyframes are interpolated linearly
// with confidence min_confidence. Before the first and after the last
// keyframe of a point only one direction exists. A point annotated nowhere
// stays missing (NaN, confidence 0); annotated points keep confidence 1.
//
// Thread-safety: LkTracker is immutable; Track may run concurrently.
#pragma once

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/tracking/tracker.h"

namespace toonstyle::tracking {

struct LkOptions {
  // Side of the square LK integration window in pixels (odd, >= 3).
  int window_size = 21;
  // Pyramid levels above the full image (0 = no pyramid); motions up to
  // about window_size * 2^levels / 2 pixels per frame are followed.
  int pyramid_levels = 3;
  // Iterations and step size (px) at which LK stops refining a level.
  int max_iterations = 30;
  double epsilon = 0.01;
  // LK's minimum eigenvalue of the window's structure tensor (normalized by
  // the window area): flatter windows are reported lost.
  double min_eigen_threshold = 1e-4;
  // A step whose forward-backward error exceeds this (px) loses the point.
  double max_fb_error = 2.0;
  // Scale (px) of accumulated forward-backward error at which a direction's
  // confidence falls to 1/e.
  double fb_confidence_scale = 4.0;
  // Confidence of a point interpolated because both directions lost it, in
  // (0, 1].
  double min_confidence = 0.05;

  // True when every field is in range; else false with `error` naming it.
  bool IsValid(std::string* error) const;
};

class LkTracker final : public Tracker {
 public:
  explicit LkTracker(LkOptions options = {}) : options_(options) {}
  std::string_view name() const override { return "lk"; }
  const LkOptions& options() const { return options_; }

  // Progress stages "lk forward" then "lk backward"; `done` counts frames of
  // tracking work (both passes together reach frames total). Errors:
  // InvalidArgument for a bad clip, annotations or options; Cancelled.
  absl::StatusOr<TrackResult> Track(const Clip& clip, const Annotations& annotations,
                                    const TrackProgress& progress = nullptr) const override;

 private:
  LkOptions options_;
};

}  // namespace toonstyle::tracking
