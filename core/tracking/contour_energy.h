// The energy of the contour tracker between two keyframes, and its
// Levenberg-Marquardt solve (issue 9; paper Section 3 on Agarwala et al.
// 2004, "Keyframe-based tracking for rotoscoping and animation").
//
// One limb, frames 0..T of an interval (0 and T are keyframes, fixed); the
// unknowns are the control points of both curves in frames 1..T-1 (4K
// numbers per frame). With samples x_s = B P (contour_spline.h), outward
// normals n_s and tau = t / T, the energy is a sum of squared residuals:
//
//   shape (Agarwala E_L, E_C): between consecutive frames, the change of
//     each control segment's length and of each second difference
//     P[k-1] - 2 P[k] + P[k+1], relative to the mean segment length;
//   keyframe shape: segment lengths and the limb width (distance of the
//     two curves' control points) against the keyframes' values blended
//     by tau;
//   edge (Agarwala E_G): 1 - edge strength at every sample;
//   appearance (Agarwala E_I): colours at x_s +- appearance_offset n_s
//     compared between consecutive frames;
//   sketch ribbon (paper Eq. 1): colours across a ribbon on both sides of
//     the curve (x_s + o n_s for o in +-ribbon_offsets) compared with the
//     same samples in both keyframes, bidirectionally: forward from the
//     first with weight 1 - tau, backward from the last with weight tau;
//   color penalty: the sample just inside keeps the limb's colour there
//     (keyframe colours blended by tau); where the keyframes show the curve
//     separating different colours, the sample just outside must stay at
//     least color_margin away from the inside colour (a hinge).
//
// Each term's residuals are scaled so that its energy per frame is its
// weight times the mean squared residual: weights do not depend on the
// number of samples. Colours are BGR in [0, 1].
//
// The Jacobian is block tridiagonal (terms couple a frame with itself, its
// neighbours and the fixed keyframes); J^T J is assembled from the samples'
// 2 x 2 blocks and solved by a sparse LDL^T (Eigen). Normals are held fixed
// within one linearization (Gauss-Newton on the sample positions).
//
// Thread-safety: pure functions over the caller's data.
#pragma once

#include <array>
#include <vector>

#include "core/tracking/contour_image.h"
#include "core/tracking/contour_limb.h"
#include "core/tracking/contour_spline.h"

namespace toonstyle::tracking {

struct EnergyOptions {
  double shape_weight = 1.0;           // Agarwala's shape term
  double keyframe_shape_weight = 0.5;  // lengths and width vs the keyframes
  double edge_weight = 0.1;            // edge term
  double appearance_weight = 1.0;      // frame-to-frame colours at the curve
  double sketch_weight = 1.0;          // paper Eq. 1 ribbon term
  double color_weight = 0.5;           // color penalty
  bool sketch = true;                  // false: Eq. 1 off (ablation)
  bool color_penalty = true;           // false: color penalty off (ablation)
  double appearance_offset = 1.5;      // px either side of the curve
  std::array<double, 3> ribbon_offsets = {3.0, 5.0, 7.0};  // px, both sides
  double color_inside = 2.5;           // px inwards: the limb colour sample
  double color_outside = 2.5;          // px outwards: the hinge sample
  double color_margin = 0.15;          // colour distance of the hinge
  int max_iterations = 10;             // Levenberg-Marquardt iterations per level
  int coarse_levels = 1;               // first solve on this many coarser levels (0-2)
  double function_tolerance = 1e-4;    // stop at this relative decrease
  double initial_lambda = 1e-3;        // damping (times diag of J^T J)
};

// One limb over frames 0..T (T >= 1).
struct IntervalProblem {
  const SplineBasis* basis = nullptr;
  std::vector<const FrameFeatures*> frames;  // T + 1
  std::vector<LimbCurves> curves;            // T + 1; 0 and T fixed
};

struct IntervalSummary {
  double initial_cost = 0;
  double final_cost = 0;
  int iterations = 0;
  std::vector<double> frame_cost;  // T + 1: each frame's share of the final energy
};

// The energy of `problem` as it stands; per_frame (optional) gets T + 1
// entries (a pairwise term's residuals are split evenly between its frames).
double EvaluateEnergy(const EnergyOptions& options, const IntervalProblem& problem,
                      std::vector<double>* per_frame = nullptr);

// Minimizes the energy over the curves of frames 1..T-1 (problem->curves
// holds the initial guess and receives the result): first with the colour
// terms sampled on options.coarse_levels coarser copies of the frames (the
// edge term only at full resolution), then at full resolution. The costs
// in the summary are at full resolution.
IntervalSummary SolveInterval(const EnergyOptions& options, IntervalProblem* problem);

}  // namespace toonstyle::tracking
