// The limbs the contour tracker follows (issue 9; paper Section 3, Fig. 3):
// the eight limb bones, each with two outline curves (contour_spline.h), and
// the proposal of those curves at a keyframe from the frame when the user
// gave only key points.
//
// Curve convention: both curves of a limb run from the proximal joint to
// the distal one; curve 0 lies on the +n side of the bone (n = the bone
// direction turned by +90 degrees in image coordinates, (dx, dy) -> (-dy,
// dx)), curve 1 on the -n side, so the outward normal of curve c is
// SampleNormals(..., side = kCurveSide[c]).
//
// Proposal (ProposeLimbCurves): the character stands against a background
// whose colour is estimated from the frame border (contour_image.h). At
// `stations` points along the bone (from `start` to `end` of its length), we
// walk from the bone outwards along +n and -n and stop at the first pixel
// that is background (foreground mask off) or whose colour differs from the
// limb's colour on the bone by more than `color_threshold` (the outline or a
// neighbouring part). Walks that find nothing within `max_half_width` times
// the bone length, or that end more than 1.6 times beyond the median of
// their side, take that median (a limb is roughly as wide along its length).
// The stopping points of each side are fitted by the spline (least squares).
//
// Thread-safety: plain values and pure functions.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "core/tracking/annotations.h"
#include "core/tracking/contour_spline.h"

namespace toonstyle::tracking {

inline constexpr int kNumLimbs = 8;
inline constexpr std::array<double, 2> kCurveSide = {+1.0, -1.0};

struct LimbBone {
  const char* name;  // as in LimbNames()
  int proximal;      // key point index (core/skeleton/joints.h)
  int distal;
};

// In the order of LimbNames().
const std::array<LimbBone, kNumLimbs>& LimbBones();

// One limb in one frame: two curves of K control points (K by 2 each).
struct LimbCurves {
  std::array<Eigen::MatrixXd, 2> control;
};

struct ProposalOptions {
  int stations = 9;              // walks along the bone
  double start = 0.1;            // first station, share of the bone length
  double end = 0.9;              // last station
  double max_half_width = 0.6;   // longest walk, share of the bone length
  double min_half_width = 1.5;   // px: a stop closer than this moves here
  double color_threshold = 60.0; // BGR distance (0-255) that ends a walk
  double background_threshold = 40.0;  // ForegroundMask threshold
};

// Curves for the bone a -> b (image pixels) in `bgr` (CV_8UC3) with
// `foreground` (CV_8U, ForegroundMask). InvalidArgument when the bone is
// shorter than 2 px or a joint is not finite.
absl::StatusOr<LimbCurves> ProposeLimbCurves(const cv::Mat& bgr, const cv::Mat& foreground,
                                             const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                             const SplineBasis& basis,
                                             const ProposalOptions& options = {});

// A user's outline polylines fitted by the spline and put into the curve
// convention above (each reversed when it runs distal to proximal; swapped
// when the first lies on the -n side of a -> b).
LimbCurves CurvesFromOutline(const LimbAnnotation& limb, const Eigen::Vector2d& a,
                             const Eigen::Vector2d& b, const SplineBasis& basis);

}  // namespace toonstyle::tracking
