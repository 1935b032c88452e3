// Drawing a tracker's result over its clip, for a user to check where to
// correct: the 17 key points (green where confident, through yellow to red
// where not, a ring where the frame is a keyframe), the bones between them,
// and the tracked limb outline curves (contour tracker).
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/skeleton/sequence.h"

namespace toonstyle::tracking {

struct OverlayStyle {
  // Key point disc radius and line thickness in pixels.
  int point_radius = 4;
  int thickness = 2;
  // Draw the bones (joint to parent) as well as the points.
  bool draw_bones = true;
  // Confidence at and above which a point is drawn green; below it the
  // colour goes through yellow to red at 0.
  double confident = 0.8;
};

// A copy of `frame` (CV_8UC3) with frame f of `seq` (kImage, #frames by 34
// points, #frames by 17 confidence) and `curves` (each #samples by 2 image
// pixels; may be null or empty) drawn over it. `keyframe` rings the points.
// Missing (NaN) points and the bones touching them are skipped.
cv::Mat DrawTrackOverlay(const cv::Mat& frame, const SkeletonSequence& seq, int f,
                         const std::vector<Eigen::MatrixXd>* curves, bool keyframe,
                         const OverlayStyle& style = {});

}  // namespace toonstyle::tracking
