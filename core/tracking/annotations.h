// Keyframe annotations a user gives for a clip (issue 9), and their JSON
// format (documented in core/tracking/README.md):
//
//   {"format": "toonstyle.annotations", "version": 1,
//    "keyframes": [
//      {"frame": 0,
//       "points": [[x, y] or null, ... 17 entries in the key point order],
//       "limbs": {                         optional, per limb name
//         "r_forearm": {"outline": [[[x, y], ...], [[x, y], ...]],   two curves
//                       "calibration": [[x, y], [x, y], [x, y], [x, y]]}}}]}
//
// Limb names are the eight limb bones of core/deform/character.h's parts
// (l_upper_arm, l_forearm, r_upper_arm, r_forearm, l_thigh, l_shin,
// r_thigh, r_shin). Outline curves are polylines of >= 2 points (the
// tracker fits its splines to them); calibration points are the four
// points of the paper's Fig. 3 (two per outline, at the limb's joints).
//
// Thread-safety: plain values and pure functions.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace toonstyle::tracking {

struct LimbAnnotation {
  std::array<Eigen::MatrixXd, 2> outline;  // each #points (>= 2) by 2
  std::optional<Eigen::Matrix<double, 4, 2>> calibration;
};

struct Keyframe {
  int frame = 0;
  Eigen::MatrixXd points;  // 17 by 2, NaN rows = not annotated
  std::map<std::string, LimbAnnotation> limbs;  // by limb name
};

struct Annotations {
  std::vector<Keyframe> keyframes;  // sorted by frame, no frame twice
};

// The eight limb names, in a stable order.
const std::vector<std::string>& LimbNames();

// Sorted, unique frames >= 0, 17 by 2 points (finite or NaN pairs), known
// limb names, curves of >= 2 finite points; InvalidArgument naming
// keyframes[i] and the field. num_frames > 0 also checks frames < num_frames.
absl::Status ValidateAnnotations(const Annotations& a, int num_frames = 0);

absl::StatusOr<Annotations> ParseAnnotationsJson(std::string_view text);
std::string AnnotationsToJson(const Annotations& a);

// Keyframes every `spacing` frames (0, spacing, 2 spacing, ... and the last
// frame) taken from a ground-truth sequence's points (#frames by 34): what
// the evaluation gives the trackers, as a user's clicks would be.
Annotations KeyframesFromTruth(const Eigen::MatrixXd& points, int spacing);

}  // namespace toonstyle::tracking
