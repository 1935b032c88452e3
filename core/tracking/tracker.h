// Trackers: a cartoon clip plus a few keyframe annotations -> the 17 key
// points on every frame (issue 9; paper Section 3).
//
//   "interpolate"  key points interpolated in time between keyframes (the
//                  floor every tracker must beat)
//   "lk"           pyramidal Lucas-Kanade point tracking from the keyframes
//                  (what a user would reach for in OpenCV; the baseline)
//   "contour"      the paper's tracker: limb outline curves tracked between
//                  keyframes (Agarwala et al. 2004 shape, edge and
//                  appearance terms, the sketch ribbon term of Eq. 1 and the
//                  color penalty), key points from the curves (Eq. 2-3)
//
// Images: BGR CV_8UC3, x right, y down, pixel centres at integers. Points:
// image pixels; a missing point is NaN (both coordinates).
//
// Thread-safety: a Tracker is immutable after MakeTracker; Track (const)
// may run from several threads at once, each call on its own clip.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"
#include "core/tracking/annotations.h"

namespace toonstyle::tracking {

// A decoded clip: every frame the same size.
struct Clip {
  std::vector<cv::Mat> frames;  // CV_8UC3 BGR
  double fps = 30.0;
};

// Frames, width, height sane and equal; InvalidArgument naming the frame.
absl::Status ValidateClip(const Clip& clip);

// What a tracker produces.
struct TrackResult {
  // kImage space, the clip's size and fps; points #frames by 34, confidence
  // #frames by 17 in [0, 1] (1 on keyframes where annotated).
  SkeletonSequence sequence;
  // Per frame, the tracked limb outlines (contour tracker only; empty
  // otherwise), for overlays: each curve a polyline #samples by 2.
  std::vector<std::vector<Eigen::MatrixXd>> curves;
  // Seconds per stage of the tracker (contour: "features", "limb
  // propagation", "bone search", "solve", "regions", "key points"), summed
  // over its worker threads, so they may add up to more than the wall time.
  std::map<std::string, double> stage_seconds;
};

// Called with (frames done, frames total, stage name); false cancels
// (the tracker returns absl::CancelledError).
using TrackProgress = std::function<bool(int done, int total, std::string_view stage)>;

class Tracker {
 public:
  virtual ~Tracker() = default;
  virtual std::string_view name() const = 0;
  // Errors: InvalidArgument for a bad clip or annotations (a keyframe
  // outside the clip, no keyframe, wrong point counts), Cancelled.
  virtual absl::StatusOr<TrackResult> Track(const Clip& clip, const Annotations& annotations,
                                            const TrackProgress& progress = nullptr) const = 0;
};

// The tracker names this version knows, in a stable order.
std::vector<std::string> KnownTrackers();

// NotFound naming the known trackers for any other name.
absl::StatusOr<std::unique_ptr<Tracker>> MakeTracker(std::string_view name);

// Option name -> value, set over a tracker's defaults (what a client sends:
// ClipHeader.tracker_options, `toonstyle extract --option name=value`).
// Names are the option structs' fields (LkOptions; ContourOptions and its
// EnergyOptions, e.g. "sketch" 0/1 for the Eq. 1 ablation); integers must be
// whole, switches 0 or 1.
using TrackerSettings = std::map<std::string, double>;

// MakeTracker with settings. InvalidArgument naming the option for an
// unknown name (listing the tracker's options), a non-integer or
// non-finite value where one is needed, or a value the options' IsValid
// refuses; NotFound for an unknown tracker.
absl::StatusOr<std::unique_ptr<Tracker>> MakeTracker(std::string_view name, const TrackerSettings& settings);

// The option names `name` takes (empty for interpolate; NotFound for an
// unknown tracker).
absl::StatusOr<std::vector<std::string>> TrackerOptionNames(std::string_view name);

}  // namespace toonstyle::tracking
