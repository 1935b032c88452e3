#include "core/tracking/contour_spline.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

namespace toonstyle::tracking {
namespace {

// Weights of control points for the Catmull-Rom spline at parameter u,
// phantom end points folded into the real ones; adds w * (value or
// derivative) into row `out` (1 by K).
void AddWeights(int k, double u, bool derivative, Eigen::RowVectorXd& out) {
  const int segments = k - 1;
  double s = std::clamp(u, 0.0, 1.0) * segments;
  int i = std::min(static_cast<int>(std::floor(s)), segments - 1);
  const double t = s - i;
  double w[4];
  if (!derivative) {
    const double t2 = t * t, t3 = t2 * t;
    w[0] = 0.5 * (-t3 + 2 * t2 - t);
    w[1] = 0.5 * (3 * t3 - 5 * t2 + 2);
    w[2] = 0.5 * (-3 * t3 + 4 * t2 + t);
    w[3] = 0.5 * (t3 - t2);
  } else {
    // d/du = d/dt * segments.
    const double t2 = t * t;
    w[0] = 0.5 * (-3 * t2 + 4 * t - 1) * segments;
    w[1] = 0.5 * (9 * t2 - 10 * t) * segments;
    w[2] = 0.5 * (-9 * t2 + 8 * t + 1) * segments;
    w[3] = 0.5 * (3 * t2 - 2 * t) * segments;
  }
  for (int j = 0; j < 4; ++j) {
    const int idx = i - 1 + j;
    if (idx < 0) {  // P[-1] = 2 P[0] - P[1]
      out(0) += 2 * w[j];
      out(1) -= w[j];
    } else if (idx >= k) {  // P[K] = 2 P[K-1] - P[K-2]
      out(k - 1) += 2 * w[j];
      out(k - 2) -= w[j];
    } else {
      out(idx) += w[j];
    }
  }
}

}  // namespace

SplineBasis MakeCatmullRomBasis(int num_control, int num_samples) {
  SplineBasis b;
  b.num_control = std::max(2, num_control);
  b.num_samples = std::max(2, num_samples);
  b.B = Eigen::MatrixXd::Zero(b.num_samples, b.num_control);
  b.D = Eigen::MatrixXd::Zero(b.num_samples, b.num_control);
  for (int i = 0; i < b.num_samples; ++i) {
    const double u = static_cast<double>(i) / (b.num_samples - 1);
    Eigen::RowVectorXd w = Eigen::RowVectorXd::Zero(b.num_control);
    AddWeights(b.num_control, u, false, w);
    b.B.row(i) = w;
    w.setZero();
    AddWeights(b.num_control, u, true, w);
    b.D.row(i) = w;
  }
  return b;
}

Eigen::MatrixXd ResamplePolyline(const Eigen::MatrixXd& polyline, int n) {
  n = std::max(2, n);
  const int m = static_cast<int>(polyline.rows());
  if (m < 2) return m == 1 ? Eigen::MatrixXd(polyline.replicate(n, 1)) : Eigen::MatrixXd::Zero(n, 2);
  std::vector<double> arc(m, 0.0);
  for (int i = 1; i < m; ++i) arc[i] = arc[i - 1] + (polyline.row(i) - polyline.row(i - 1)).norm();
  Eigen::MatrixXd out(n, 2);
  const double total = arc[m - 1];
  int seg = 0;
  for (int i = 0; i < n; ++i) {
    const double s = total * i / (n - 1);
    while (seg < m - 2 && arc[seg + 1] < s) ++seg;
    const double len = arc[seg + 1] - arc[seg];
    const double t = len > 0 ? std::clamp((s - arc[seg]) / len, 0.0, 1.0) : 0.0;
    out.row(i) = (1 - t) * polyline.row(seg) + t * polyline.row(seg + 1);
  }
  return out;
}

Eigen::MatrixXd FitControlPoints(const SplineBasis& basis, const Eigen::MatrixXd& polyline) {
  const Eigen::MatrixXd q = ResamplePolyline(polyline, basis.num_samples);
  return basis.B.colPivHouseholderQr().solve(q);
}

Eigen::MatrixXd SampleNormals(const SplineBasis& basis, const Eigen::MatrixXd& control,
                              double side) {
  const Eigen::MatrixXd t = basis.D * control;
  Eigen::MatrixXd n(t.rows(), 2);
  for (int i = 0; i < t.rows(); ++i) {
    const double len = t.row(i).norm();
    if (len < 1e-9) {
      n.row(i).setZero();
    } else {
      n(i, 0) = -t(i, 1) / len * side;
      n(i, 1) = t(i, 0) / len * side;
    }
  }
  return n;
}

double NearestParameter(const SplineBasis& basis, const Eigen::MatrixXd& control,
                        const Eigen::Vector2d& p) {
  const Eigen::MatrixXd s = basis.B * control;
  int best = 0;
  for (int i = 1; i < s.rows(); ++i) {
    if ((s.row(i).transpose() - p).squaredNorm() < (s.row(best).transpose() - p).squaredNorm())
      best = i;
  }
  return static_cast<double>(best) / (s.rows() - 1);
}

Eigen::Vector2d CurvePoint(const Eigen::MatrixXd& control, double u) {
  Eigen::RowVectorXd w = Eigen::RowVectorXd::Zero(control.rows());
  AddWeights(static_cast<int>(control.rows()), u, false, w);
  return (w * control).transpose();
}

}  // namespace toonstyle::tracking
