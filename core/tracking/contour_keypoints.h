// Key points of the contour tracker (issue 9): the paper's Eq. 2-3 for
// joints on limbs, and a similarity fit of an image region for the points
// that lie on no limb (pelvis, spine, thorax, neck, head) and for the
// initial guess of a limb between keyframes.
//
// Eq. 2-3 (nnsf.md): a joint is a fixed blend of two calibration points,
// one on each outline, p = w p1 + (1 - w) p2. We keep the residual offset
// across the p1-p2 line as well, p = p2 + w (p1 - p2) + v perp(p1 - p2)
// (perp turns by +90 degrees), which is Eq. 2 when v = 0 and reproduces a
// joint exactly under any similarity of the calibration points (a joint
// drawn off the line between the outlines, as at a bent knee, stays off it).
//
// Thread-safety: plain values and pure functions.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/tracking/contour_image.h"

namespace toonstyle::tracking {

struct JointWeights {
  double w = 0.5;  // along p2 -> p1
  double v = 0.0;  // across, in units of |p1 - p2|
};

// The weights that reproduce `joint` from p1, p2 (p1 == p2 gives w = 0.5,
// v = 0: the joint becomes their common point).
JointWeights SolveJointWeights(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2,
                               const Eigen::Vector2d& joint);
Eigen::Vector2d ApplyJointWeights(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2,
                                  const JointWeights& weights);

// x' = [a -b; b a] (x - center) + center + t.
struct Similarity {
  double a = 1, b = 0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  Eigen::Vector2d Apply(const Eigen::Vector2d& x) const;
};

// Pixels of a region of a reference frame and their colours.
struct RegionTemplate {
  Eigen::MatrixXd points;  // #samples by 2, image pixels
  Eigen::MatrixXd colors;  // #samples by 3, BGR in [0, 1] (FrameFeatures)
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // mean of points
};

// Samples `points` (#n by 2) in `features` (the centre is their mean);
// with max_samples > 0, every k-th point so that at most that many remain.
RegionTemplate MakeTemplate(const FrameFeatures& features, const Eigen::MatrixXd& points,
                            int max_samples = 600);

// Foreground pixels (mask CV_8U != 0) within `radius` px of the polyline
// (#m >= 1 by 2), on a grid of `step` px; #n by 2.
Eigen::MatrixXd RegionAround(const cv::Mat& mask, const Eigen::MatrixXd& polyline, double radius,
                             int step);

// The similarity that maps the template onto `frame` best (Gauss-Newton on
// the colour differences with Cauchy weights, scale 0.1, so that occluding
// parts count little; coarse to fine over the pyramid of FrameFeatures,
// starting at `init`); `rms` (optional) gets the final RMS colour error.
Similarity FitSimilarity(const RegionTemplate& region, const FrameFeatures& frame,
                         const Similarity& init, double* rms = nullptr);

// The RMS colour error of `s` on pyramid level `level` (0 = finest, 1 and
// 2 the coarse copies, where a guess a few pixels off still scores well).
double SimilarityError(const RegionTemplate& region, const FrameFeatures& frame,
                       const Similarity& s, int level = 0);

// Bone-length prior between two keyframes (the limbs hidden behind the
// body, whose outlines give little evidence, drift off their bones). Each
// bone of KinematicBones() (head on the neck, upper arms and thighs from
// the shoulders and hips, forearms and shins from the elbows and knees),
// parents first, keeps the direction from its proximal joint (as already
// placed) to its tracked distal joint, and its length becomes
//   L(tau) + c (tracked length - L(tau)),
// L(tau) its 2-D length interpolated linearly in time between the
// keyframes, c the distal point's confidence: c = 1 keeps the tracked point
// exactly, c = 0 puts it at the bone length. (Interpolating the bones'
// joint angles as well was tried and lost on the legs: a knee bends and
// straightens again between keyframes half a stride apart.)
struct KinematicBone {
  int proximal, distal;  // key points
};
const std::vector<KinematicBone>& KinematicBones();

// key_a, key_b: the keyframes' key points (17 by 2, NaN = missing).
// points: T + 1 frames of 17 by 2 (frames 0 and T are the keyframes; only
// 1..T-1 change); confidence: T + 1 frames of 17 in [0, 1]. A bone missing
// in either keyframe, or with a joint missing in a frame, is left as it is.
// frame_size (width, height; 0 = unknown): a joint that the bone's angle
// against its reference (the upper bone for forearms and shins, else the
// torso's pelvis -> neck), interpolated between the keyframes, puts outside
// the frame goes there, at the interpolated length, whatever was tracked
// (a part that left the frame leaves no evidence in it; the jump's arms).
void ApplyKinematicPrior(const Eigen::MatrixXd& key_a, const Eigen::MatrixXd& key_b,
                         const std::vector<Eigen::VectorXd>& confidence,
                         std::vector<Eigen::MatrixXd>* points,
                         const Eigen::Vector2d& frame_size = Eigen::Vector2d::Zero());

}  // namespace toonstyle::tracking
