// Region propagation for the contour tracker (issue 9): a region of a
// keyframe (RegionTemplate, contour_keypoints.h) carried frame by frame to
// the other end of an interval by similarity fits, which gives the initial
// guess of a limb's curves and the key points on no limb.
//
// Each frame's fit starts from the best (by the colour error on the
// half-resolution copy) of: the previous frame's similarity; its
// constant-velocity extrapolation; with hints.body (the torso's
// similarities over the same frames) the torso's displacement of the
// region; on the first frame (where there is no velocity yet) the
// translation interpolated towards hints.end_shift (the region's
// displacement between the keyframes from their key points). With
// hints.anchors (per frame, the joint a limb hangs from as its parent
// tracked it) the limb turned about it by -40..40 degrees from the previous
// angle is tried too, fitted separately and kept when its fitted colour
// error is lower. With hints.search, a fit that matches much worse than the
// previous frame's (rms above 2 x previous + 0.03) triggers a translation
// search within 96 px on the coarsest level and a refit; only the torso and
// head search (limbs have look-alike twins, left and right, to latch onto).
//
// Thread-safety: pure functions.
#pragma once

#include <limits>
#include <vector>

#include <Eigen/Core>

#include "core/tracking/contour_image.h"
#include "core/tracking/contour_keypoints.h"

namespace toonstyle::tracking {

struct PropagationHints {
  Eigen::Vector2d end_shift = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  bool search = false;
  const std::vector<Similarity>* body = nullptr;          // #frames, or null
  const std::vector<Eigen::Vector2d>* anchors = nullptr;  // #frames (NaN = unknown), or null
};

// Similarities (one per entry of `frames`; identity at `from`) carrying
// `region`, sampled in frames[from], to every frame from `from` towards
// `to` (inclusive); entries outside that range stay the identity.
// rms (optional) gets each frame's RMS colour error of the fit (0 at
// `from`), for weighting this propagation against the other direction's.
std::vector<Similarity> PropagateRegion(const RegionTemplate& region,
                                        const std::vector<const FrameFeatures*>& frames, int from,
                                        int to, const PropagationHints& hints = {},
                                        std::vector<double>* rms = nullptr);

// How much a propagated frame is trusted: 1 / (1 + (rms / 0.1)^2), the
// colour error of its fit (BGR in [0, 1]) against the same 0.1 at which
// FitSimilarity's Cauchy weights halve.
double FitQuality(double rms);

// The translation of `s` (rotation kept) within 96 px that matches the
// region best on the coarsest level (4 px steps, at most 200 samples).
Similarity SearchTranslation(const RegionTemplate& region, const FrameFeatures& frame,
                             const Similarity& s);

}  // namespace toonstyle::tracking
