// Outline curves of the contour tracker (issue 9) as uniform Catmull-Rom
// splines: a curve is K control points (K by 2, image pixels) through which
// the spline passes; its S samples are a fixed linear map of the control
// points, samples = B * P (S by K times K by 2), and so are its tangents,
// D * P. Every energy term of contour_energy.h works on samples, so its
// Jacobian with respect to the control points is the chain rule through B.
//
// End conditions: phantom points P[-1] = 2 P[0] - P[1] and P[K] = 2 P[K-1] -
// P[K-2] (the spline ends in P[0] and P[K-1] with the chord's direction).
//
// Thread-safety: plain values and pure functions.
#pragma once

#include <Eigen/Core>

namespace toonstyle::tracking {

struct SplineBasis {
  int num_control = 0;  // K >= 2
  int num_samples = 0;  // S >= 2, sample i at spline parameter i / (S - 1)
  Eigen::MatrixXd B;    // S by K: samples = B * P
  Eigen::MatrixXd D;    // S by K: d samples / d parameter = D * P
};

// The basis for K control points and S samples (K >= 2, S >= 2).
SplineBasis MakeCatmullRomBasis(int num_control, int num_samples);

// `n` (>= 2) points spaced evenly by arc length along `polyline` (#points
// >= 2 by 2), first and last kept; n by 2.
Eigen::MatrixXd ResamplePolyline(const Eigen::MatrixXd& polyline, int n);

// Control points (K by 2) whose samples best fit `polyline` resampled by arc
// length (least squares).
Eigen::MatrixXd FitControlPoints(const SplineBasis& basis, const Eigen::MatrixXd& polyline);

// Unit normals (S by 2) of the samples D * P turned by +90 degrees in image
// coordinates ((tx, ty) -> (-ty, tx)), times `side` (+1 or -1). A
// degenerate tangent gives the normal (0, 0).
Eigen::MatrixXd SampleNormals(const SplineBasis& basis, const Eigen::MatrixXd& control,
                              double side);

// Parameter in [0, 1] of the sample nearest to `p` (on the sampled curve).
double NearestParameter(const SplineBasis& basis, const Eigen::MatrixXd& control,
                        const Eigen::Vector2d& p);

// The curve point at parameter u in [0, 1] (evaluated exactly, not sampled).
Eigen::Vector2d CurvePoint(const Eigen::MatrixXd& control, double u);

}  // namespace toonstyle::tracking
