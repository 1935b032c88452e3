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

// A root for `postures` (#frames by 34, e.g. a translation) that keeps the
// contacts of the source (source_postures, source_root: the same #frames):
//   - horizontal: from frame t-1 to t, while a foot is planted in the source
//     at both frames, the root moves by minus that foot's pelvis-relative
//     motion in `postures` (the foot stays where it was put down); otherwise
//     it moves as the source's root did;
//   - vertical: on frames with a planted foot, the root is placed so that
//     foot's ankle is at the source ankle's height; between contacts the
//     correction to the source's root height is interpolated linearly (a
//     jump keeps its arc), then smoothed (smooth_seconds). Without any
//     contact the correction is the constant that keeps the lowest ankle's
//     mean height. Finally no ankle goes below the source's ground level
//     (GroundLevel): a frame that would is lifted by the difference.
// Starts at the source's root in frame 0 (horizontally).
Eigen::MatrixXd KeepContactsRoot(const Eigen::MatrixXd& postures,
                                 const Eigen::MatrixXd& source_postures,
                                 const Eigen::MatrixXd& source_root, double fps,
                                 double height, const ContactOptions& options = {});

}  // namespace toonstyle
