// Ground contacts of the feet, and a root trajectory that keeps them: what
// stops a re-posed clip from sliding its feet or sinking into the floor.
//
// World positions of a clip are root + posture: root is #frames by 2 (the
// pelvis, y up), a posture row is pelvis-relative [x^1, y^1, ..., y^17]
// (joints.h). Lengths are in the clip's unit; `height` (the standing height,
// bones.h StandingHeight) makes every tolerance relative, so the same options
// serve template units, centimetres and pixels.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <Eigen/Core>

namespace toonstyle {

struct ContactOptions {
  // A foot is on the ground when its ankle is within this fraction of the
  // standing height above the clip's ground level...
  double height_tolerance = 0.04;
  // ...and (for detection in a source clip) moves slower than this many
  // standing heights per second.
  double speed_tolerance = 0.4;
  // The ground level: this quantile of the lower ankle's height over the clip
  // (robust to a few frames of foot sliding below the rest).
  double ground_quantile = 0.05;
  // Smoothing of the root's height correction, in seconds (Gaussian sigma).
  double smooth_seconds = 0.05;
  // KeepFootClearance: a swinging foot stays at least this fraction of the
  // standing height above the ground, or as high as the source's was.
  double clearance = 0.02;
};

// Per frame, whether each foot is planted: column 0 right ankle, 1 left.
using ContactMask = Eigen::Array<bool, Eigen::Dynamic, 2>;

// Ground level of a clip (see ContactOptions::ground_quantile).
double GroundLevel(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                   const ContactOptions& options = {});

// Planted feet: near the ground (height_tolerance) and, if use_speed, slow
// (speed_tolerance; the speed of frame t is that from t-1 to t, frame 0 takes
// frame 1's). fps > 0, height > 0.
ContactMask DetectContacts(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                           double fps, double height, bool use_speed = true,
                           const ContactOptions& options = {});

// How firmly each foot of a clip is on the ground, per frame (#frames by 2,
// column 0 right ankle, 1 left): 2 - 2^(h / band) for an ankle h above the
// ground level (band = height_tolerance x height; 0 above it), divided by
// 1 + (v / v0)^4 for its speed v (v0 = speed_tolerance x height per second:
// a sharp fall-off, so a swing foot skimming the ground at walking speed
// weighs ~1% of a planted one).
// 1 for a still foot on the ground, near 0 for one in the air or skimming
// fast over the ground.
Eigen::MatrixXd ContactWeights(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                               double fps, double height, const ContactOptions& options = {});

// A root for `postures` (#frames by 34, e.g. a translation) that keeps the
// contacts of the source (source_postures, source_root: the same #frames),
// weighted by ContactWeights of the source:
//   - horizontal: each step of the root, from frame t-1 to t, is the
//     weighted mean over the feet of the step that makes the new foot move
//     over the ground exactly as the source's foot did (a planted foot stays
//     planted, a foot the source let roll or slide does the same, no more),
//     and of the source root's own step (a small fixed weight, which rules
//     when no foot is down);
//   - vertical: on frames with a foot firmly down (weight >= 1/2), the root
//     is placed so that the feet's ankles are, weighted, at the source
//     ankles' heights; between those frames the correction to the source's
//     root height is interpolated linearly (a jump keeps its arc), then
//     smoothed (smooth_seconds). Without any contact the correction is the
//     constant that keeps the lowest ankle's mean height. Finally no ankle
//     goes below the source's ground level (GroundLevel): a frame that would
//     is lifted by the difference.
// Starts at the source's root in frame 0 (horizontally).
Eigen::MatrixXd KeepContactsRoot(const Eigen::MatrixXd& postures,
                                 const Eigen::MatrixXd& source_postures,
                                 const Eigen::MatrixXd& source_root, double fps,
                                 double height, const ContactOptions& options = {});

// The postures with no swinging foot dragging over the ground: on frames
// where a source foot is not firmly down (ContactWeights < 1/2) and the new
// ankle (with `root`) is lower above the source's ground than
// min(the source ankle's height, clearance x height), the ankle is raised by
// a smooth envelope of those shortfalls (Gaussian bumps of smooth_seconds,
// so the fix adds no jitter) and the leg re-posed by two-bone IK in the
// image plane (the knee kept on its side, thigh and shin keeping this
// frame's 2D lengths). Other joints are unchanged.
Eigen::MatrixXd KeepFootClearance(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                                  const Eigen::MatrixXd& source_postures,
                                  const Eigen::MatrixXd& source_root, double fps, double height,
                                  const ContactOptions& options = {});

}  // namespace toonstyle
