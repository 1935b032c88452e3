// ResampleLinear / SmoothRows (resample.h).
#include "core/motion/resample.h"

#include <algorithm>
#include <cmath>

namespace toonstyle::motion {

Eigen::MatrixXd ResampleLinear(const Eigen::MatrixXd& clip, int frames) {
  const int n = static_cast<int>(clip.rows());
  Eigen::MatrixXd out(frames, clip.cols());
  for (int k = 0; k < frames; ++k) {
    const double u = frames == 1 ? 0.5 : static_cast<double>(k) / (frames - 1);
    const double t = u * (n - 1);
    const int i0 = std::clamp(static_cast<int>(std::floor(t)), 0, n - 1);
    const int i1 = std::min(i0 + 1, n - 1);
    const double w = t - i0;
    out.row(k) = (1 - w) * clip.row(i0) + w * clip.row(i1);
  }
  return out;
}

Eigen::MatrixXd SmoothRows(const Eigen::MatrixXd& m, double sigma) {
  if (!(sigma > 0) || m.rows() < 2) return m;
  const int half = static_cast<int>(std::ceil(3 * sigma));
  Eigen::VectorXd w(2 * half + 1);
  for (int i = -half; i <= half; ++i) w(i + half) = std::exp(-0.5 * i * i / (sigma * sigma));
  const Eigen::Index n = m.rows();
  Eigen::MatrixXd out(n, m.cols());
  for (Eigen::Index t = 0; t < n; ++t) {
    Eigen::RowVectorXd acc = Eigen::RowVectorXd::Zero(m.cols());
    double total = 0;
    for (int i = -half; i <= half; ++i) {
      const Eigen::Index s = t + i;
      if (s < 0 || s >= n) continue;
      acc += w(i + half) * m.row(s);
      total += w(i + half);
    }
    out.row(t) = acc / total;
  }
  return out;
}

}  // namespace toonstyle::motion
