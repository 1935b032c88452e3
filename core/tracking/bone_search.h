// Articulated search of a limb bone between two keyframes (issue 9): the
// initial guess of the contour tracker for a limb whose motion is too fast
// or too hidden for frame-to-frame region fits (a running stride turns a
// shin by 20 degrees a frame; the rear arm swings behind the torso).
//
// Given per frame the bone's proximal joint (as its parent, the torso or
// the upper limb, placed it) and its length (interpolated between the
// keyframes), the only unknown is the bone's image angle. Each frame's
// angles are scored on a grid of `bins` angles by the keyframes' appearance
// of the limb (BoneTemplate: the samples across the limb between its two
// outline curves, in the bone's own frame) placed at that angle: the mean of
// min(|c - c_key|^2, truncation^2) / truncation^2 over the samples (0 = a
// perfect match, 1 = nothing matches; truncation makes the pixels the torso
// or the other limbs cover count as a miss, not as an outlier), the better
// of the two keyframes' templates. The path through all frames of the
// interval together is the one of least total
//   sum_f cost_f(angle_f) + smoothness * ((angle_f - angle_f-1) / step_scale)^2,
// with steps of at most max_step, and its ends fixed to the keyframes'
// angles (dynamic programming over the grid: exact for the grid, both
// keyframes at once, no drift), then refined off the grid per frame by a
// parabola through the costs of the chosen angle and its neighbours.
//
// Thread-safety: pure functions.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/tracking/contour_image.h"

namespace toonstyle::tracking {

// A limb's appearance at a keyframe in the bone's frame.
struct BoneTemplate {
  // #S by 2: (along, across) in bone lengths, from the proximal joint;
  // along the bone direction and its +90 degree turn (image coordinates).
  Eigen::MatrixXd local;
  Eigen::MatrixXd colors;  // #S by 3, BGR in [0, 1] (FrameFeatures)
};

// points: #S by 2 image pixels in `frame` (e.g. the samples between the
// limb's curves); prox, dist: the bone's joints there (distinct).
BoneTemplate MakeBoneTemplate(const FrameFeatures& frame, const Eigen::MatrixXd& points,
                              const Eigen::Vector2d& prox, const Eigen::Vector2d& dist);

// The cost of the bone at image angle `angle` (radians, atan2(dy, dx)) from
// `prox` with `length`, as defined above, in [0, 1].
double BoneCost(const BoneTemplate& bone, const FrameFeatures& frame, const Eigen::Vector2d& prox,
                double length, double angle, double truncation);

struct BoneSearchOptions {
  int bins = 180;               // angles on the full turn (2 degrees)
  double truncation = 0.15;     // colour distance (BGR in [0, 1]) counted as a miss
  double smoothness = 0.05;     // weight of a step of step_scale, against costs in [0, 1]
  double step_scale = 0.26;     // radians (15 degrees)
  double max_step = 0.8;        // radians (46 degrees) per frame at most
};

struct BonePath {
  std::vector<double> angle;  // #frames, radians
  std::vector<double> cost;   // #frames, the match cost at the chosen angle (0 at fixed ends)
};

// frames: the interval's features (frames 0 and T = frames.size() - 1 are
// the keyframes); prox, length: per frame; templates: one or two (null
// entries skipped); angle_first / angle_last: the keyframes' angles, NaN
// where that end is free (a one-sided interval). Frames whose prox is not
// finite keep the previous frame's angle at cost 1.
BonePath SearchBonePath(const std::vector<const FrameFeatures*>& frames,
                        const std::vector<Eigen::Vector2d>& prox, const std::vector<double>& length,
                        const std::vector<const BoneTemplate*>& templates, double angle_first,
                        double angle_last, const BoneSearchOptions& options = {});

}  // namespace toonstyle::tracking
