// Dynamic time warping between two clips (evaluation.md "Style translation":
// translation error = mean per-joint distance after DTW).
//
// A clip is a #frames by 2J matrix of key point rows [x^1, y^1, ..., x^J,
// y^J]; for postures J = 17 (#frames by 34, core/skeleton/joints.h). The
// cost of matching frame i of `a` with frame j of `b` is the mean over the J
// joints of the Euclidean distance between the two positions of that joint,
// so a DTW cost reads directly in template units per joint.
//
// The warping path uses the classic steps (1,1), (1,0), (0,1) from (0,0) to
// (n-1, m-1) (Sakoe & Chiba 1978) and minimises the summed frame cost. Ties
// in the back-tracking prefer the diagonal step, then the step in `a`, so the
// path is deterministic.
//
// Memory is one double per cell of the n x m grid; grids of more than
// kMaxDtwCells cells are rejected rather than allocated.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace toonstyle::motion {

// Largest n * m grid Dtw will allocate (400 MB of doubles).
inline constexpr int64_t kMaxDtwCells = 50'000'000;

struct DtwOptions {
  // Sakoe-Chiba radius in frames around the diagonal scaled to the n x m
  // grid (cell (i, j) is allowed when |j - i (m-1)/(n-1)| <= band, widened by
  // the fewest cells that keep a path possible); -1 = no constraint.
  int band = -1;
};

struct DtwResult {
  // Sum of the frame costs along the path.
  double total_cost = 0.0;
  // total_cost / path.size(): the mean per-joint distance of matched frames.
  double mean_cost = 0.0;
  // Matched (frame of a, frame of b) pairs from (0, 0) to (n-1, m-1), each
  // index non-decreasing and advancing by at most one per step.
  std::vector<std::pair<int, int>> path;
};

// Mean over joints of the Euclidean joint distance between row i of a and
// row j of b (both 2J columns; not checked: callers validate).
double FrameCost(const Eigen::MatrixXd& a, int i, const Eigen::MatrixXd& b,
                 int j);

// DTW of a (#frames n by 2J) against b (#frames m by 2J). Errors: an empty
// clip, an odd or different column count, a non-finite entry (frame and
// column named), a negative band other than -1, or a grid over kMaxDtwCells.
absl::StatusOr<DtwResult> Dtw(const Eigen::MatrixXd& a,
                              const Eigen::MatrixXd& b,
                              const DtwOptions& options = {});

// Mean frame cost of a and b over the given (frame of a, frame of b) pairs,
// e.g. a DTW path or AlignedPairs of one. Errors: empty path, an index out of
// range, mismatched column counts.
absl::StatusOr<double> MeanJointError(
    const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
    const std::vector<std::pair<int, int>>& path);

// One pair per frame of a: for every frame i of a on the path, (i, j) with j
// the middle frame of b matched to i (the lower middle of an even run). This
// resamples b onto a's time line, giving time-aligned frame pairs (e.g. for a
// per-style linear map, Hsu et al. 2005). The path must be a valid DTW path
// (sorted by frame of a); the result has path.back().first + 1 entries.
std::vector<std::pair<int, int>> AlignedPairs(
    const std::vector<std::pair<int, int>>& path);

// b resampled onto a's frames: row i is row j of b for the i-th pair of
// AlignedPairs(path). Errors: empty path, an index of b out of range.
absl::StatusOr<Eigen::MatrixXd> ResampleOnto(
    const Eigen::MatrixXd& b, const std::vector<std::pair<int, int>>& path);

}  // namespace toonstyle::motion
