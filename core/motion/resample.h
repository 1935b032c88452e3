// Resampling and smoothing of clips over time, shared by the product's
// translation (core/style) and the evaluation (core/eval, core/harness).
//
// A clip is a #frames by c matrix, one row per frame (e.g. #frames by 34
// key points, #frames by 2 root trajectory, #frames by k codes).
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <Eigen/Core>

namespace toonstyle::motion {

// Linear interpolation of `clip` (>= 1 row) onto `frames` (>= 1) samples over
// normalized time [0, 1]: first and last rows are kept; a one-frame result
// takes the middle instant.
Eigen::MatrixXd ResampleLinear(const Eigen::MatrixXd& clip, int frames);

// Gaussian smoothing of the rows of m over time (sigma in frames; edges
// renormalized so a constant signal stays constant). sigma <= 0: m itself.
Eigen::MatrixXd SmoothRows(const Eigen::MatrixXd& m, double sigma_frames);

}  // namespace toonstyle::motion
