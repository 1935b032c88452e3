// The paper's contour tracker (issue 9; Liang, Xiao & Zhuang 2012 Section
// 3, on Agarwala et al. 2004): limb outline curves tracked between
// keyframes, key points from the curves (Eq. 2-3).
//
// Per keyframe and limb (the eight limb bones of contour_limb.h):
//   - curves: the annotation's outlines, else proposed from the frame
//     (ProposeLimbCurves: foreground against the border's colour, walks
//     across the bone to the limb's edges, a spline fit);
//   - calibration points: the annotation's four points put on the curves
//     (each on its nearest curve, proximal / distal by position), else the
//     curve ends;
//   - Eq. 2-3 weights of the limb's two joints (contour_keypoints.h).
// Per interval between consecutive keyframes, all frames together:
//   1. initial guess: the limb region (between its curves) of each keyframe
//      followed by a similarity fit frame by frame, forward from the first
//      and backward from the last keyframe (contour_propagate.h); the two
//      proposals blended by time (1 - tau, tau) times each one's fit
//      quality (FitQuality), so a direction that lost the limb hands over;
//      with bone_search, a second initial guess from the articulated
//      search (bone_search.h): the limb's angle about its parent's joint
//      (the torso's for upper limbs, the solved upper limb's distal joint
//      for forearms and shins) over all frames of the interval at once,
//      scored by both keyframes' appearance of the limb;
//   2. Levenberg-Marquardt on the interval's energy (contour_energy.h),
//      from each guess where the two differ by more than 2% of the height;
//      the lower final energy wins (confidence then from the search's match
//      cost, see SearchLimb);
//   3. joints by Eq. 2-3 with the weights blended between the keyframes
//      (a joint on two limbs, e.g. the elbow, averages both);
//   4. pelvis, spine, thorax, neck and the limb roots by a similarity fit
//      of the torso region (foreground within a quarter torso length of the
//      pelvis-spine-thorax-neck chain), the head, hands and feet by their
//      regions, forward and backward, blended as in step 1; every estimate
//      of a point (a limb's, a region's) averaged with weight
//      1 / (1 + (d / 0.05 h)^2), d its forward-backward distance; a head,
//      hand or foot region with no pixels at one keyframe (outside the
//      frame) moves with the torso from there instead (rigid_fallback);
//   5. the bone-length prior (kinematic_prior; ApplyKinematicPrior in
//      contour_keypoints.h): each limb joint and the head keep their
//      direction from the parent joint, their length pulled to the bone's
//      length interpolated between the keyframes by 1 - confidence; a
//      joint that its bone's angle (interpolated between the keyframes
//      against the upper bone or the torso) puts outside the frame goes
//      there (a part that left the frame has no evidence in it).
// Frames before the first or after the last keyframe get the one-sided
// propagation of step 1 (no solve: nothing fixes the other end).
// Confidence of a tracked point: 1 / (1 + (d / (0.05 h))^2) with d the
// distance of its forward and backward estimates (before the solve, so it
// measures how well the two keyframes agree) and h the character's height
// (the keyframes' key point extent); at least 0.05. Annotated points at
// keyframes are returned as given, confidence 1.
//
// Output: kImage points (no Eq. 4 unification: that is done downstream by
// core/skeleton/unify.h); TrackResult::curves per frame holds 16 polylines,
// curve c of limb i at index 2 i + c (num_samples by 2, 0 by 2 where the
// limb was not tracked).
//
// Thread-safety: the tracker is immutable; Track may run concurrently.
#pragma once

#include <memory>

#include "core/tracking/bone_search.h"
#include "core/tracking/contour_energy.h"
#include "core/tracking/contour_limb.h"
#include "core/tracking/tracker.h"

namespace toonstyle::tracking {

struct ContourOptions {
  int control_points = 5;   // per curve
  int samples = 16;         // per curve, for the energy and the overlays
  EnergyOptions energy;     // weights, Eq. 1 and color penalty switches
  ProposalOptions proposal; // curves at keyframes without outlines
  int threads = 2;          // limbs solved in parallel (1 = sequential)
  // The initial guess of each limb by the articulated search of its angle
  // about its parent's joint over the whole interval (bone_search.h); false:
  // by frame-to-frame region fits (contour_propagate.h; ablation).
  bool bone_search = true;
  BoneSearchOptions bone;
  // Between keyframes, pull each limb joint and the head towards its bone
  // length interpolated from the keyframes, by one minus the point's
  // confidence (ApplyKinematicPrior, contour_keypoints.h); false: the
  // tracked points as they are (ablation).
  bool kinematic_prior = true;
  // A head, hand or foot region with no pixels at one keyframe (outside
  // the frame) moves with the torso from there, as the other direction's
  // estimate (blended and confidence-weighted like any); false: the one
  // direction that has the region alone, at full confidence (ablation).
  bool rigid_fallback = true;

  // Empty when valid; else names the field.
  bool IsValid(std::string* error) const;
};

std::unique_ptr<Tracker> MakeContourTracker(const ContourOptions& options = {});

}  // namespace toonstyle::tracking
