#include "core/tracking/bone_search.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace toonstyle::tracking {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

double Wrap(double a) { return std::remainder(a, 2 * kPi); }

}  // namespace

BoneTemplate MakeBoneTemplate(const FrameFeatures& frame, const Eigen::MatrixXd& points,
                              const Eigen::Vector2d& prox, const Eigen::Vector2d& dist) {
  BoneTemplate t;
  const Eigen::Vector2d axis = dist - prox;
  const double length2 = axis.squaredNorm();
  const Eigen::Vector2d normal(-axis.y(), axis.x());
  t.local.resize(points.rows(), 2);
  t.colors.resize(points.rows(), 3);
  for (int i = 0; i < points.rows(); ++i) {
    const Eigen::Vector2d d = points.row(i).transpose() - prox;
    t.local(i, 0) = d.dot(axis) / length2;
    t.local(i, 1) = d.dot(normal) / length2;
    Eigen::Vector3d c;
    SampleColor(frame, points(i, 0), points(i, 1), &c, nullptr, nullptr);
    t.colors.row(i) = c.transpose();
  }
  return t;
}

double BoneCost(const BoneTemplate& bone, const FrameFeatures& frame, const Eigen::Vector2d& prox,
                double length, double angle, double truncation) {
  const int n = static_cast<int>(bone.local.rows());
  if (n == 0) return 1.0;
  const Eigen::Vector2d axis = length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  const Eigen::Vector2d normal(-axis.y(), axis.x());
  const double t2 = truncation * truncation;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d x = prox + bone.local(i, 0) * axis + bone.local(i, 1) * normal;
    Eigen::Vector3d c;
    SampleColor(frame, x.x(), x.y(), &c, nullptr, nullptr);
    sum += std::min((c - bone.colors.row(i).transpose()).squaredNorm(), t2);
  }
  return sum / (n * t2);
}

BonePath SearchBonePath(const std::vector<const FrameFeatures*>& frames,
                        const std::vector<Eigen::Vector2d>& prox, const std::vector<double>& length,
                        const std::vector<const BoneTemplate*>& templates, double angle_first,
                        double angle_last, const BoneSearchOptions& options) {
  const int n = static_cast<int>(frames.size());
  const int bins = std::max(8, options.bins);
  const double step = 2 * kPi / bins;
  auto angle_of = [&](int i) { return -kPi + i * step; };
  auto bin_of = [&](double a) {
    const int i = static_cast<int>(std::lround((Wrap(a) + kPi) / step));
    return ((i % bins) + bins) % bins;
  };
  BonePath path;
  path.angle.assign(n, 0.0);
  path.cost.assign(n, 0.0);
  if (n == 0) return path;

  // Match costs on the grid (fixed ends need none).
  std::vector<std::vector<double>> cost(n, std::vector<double>(bins, 1.0));
  for (int f = 0; f < n; ++f) {
    if ((f == 0 && std::isfinite(angle_first)) || (f == n - 1 && std::isfinite(angle_last))) continue;
    if (!prox[f].allFinite() || !(length[f] > 0)) continue;
    for (int i = 0; i < bins; ++i) {
      double best = 1.0;
      for (const BoneTemplate* t : templates) {
        if (t != nullptr) {
          best = std::min(best, BoneCost(*t, *frames[f], prox[f], length[f], angle_of(i),
                                         options.truncation));
        }
      }
      cost[f][i] = best;
    }
  }

  // Dynamic programming over the grid, ends fixed where given.
  const int reach = std::max(1, static_cast<int>(options.max_step / step));
  std::vector<double> transition(2 * reach + 1);
  for (int d = -reach; d <= reach; ++d) {
    const double s = d * step / options.step_scale;
    transition[d + reach] = options.smoothness * s * s;
  }
  std::vector<double> total(bins), next(bins);
  std::vector<std::vector<int>> from(n, std::vector<int>(bins, -1));
  if (std::isfinite(angle_first)) {
    std::fill(total.begin(), total.end(), kInf);
    total[bin_of(angle_first)] = 0;
  } else {
    total = cost[0];
  }
  const int fixed_last = std::isfinite(angle_last) ? bin_of(angle_last) : -1;
  for (int f = 1; f < n; ++f) {
    for (int j = 0; j < bins; ++j) {
      if (f == n - 1 && fixed_last >= 0 && j != fixed_last) {
        next[j] = kInf;
        continue;
      }
      double best = kInf;
      int arg = -1;
      for (int d = -reach; d <= reach; ++d) {
        const int i = ((j - d) % bins + bins) % bins;
        const double v = total[i] + transition[d + reach];
        if (v < best) {
          best = v;
          arg = i;
        }
      }
      next[j] = best + (f == n - 1 && fixed_last >= 0 ? 0.0 : cost[f][j]);
      from[f][j] = arg;
    }
    std::swap(total, next);
  }
  int j = fixed_last >= 0 ? fixed_last
                          : static_cast<int>(std::min_element(total.begin(), total.end()) - total.begin());
  if (!std::isfinite(total[j])) {
    // The ends are further apart than max_step allows over the interval:
    // turn at constant speed the shorter way (nothing better is known).
    const double a0 = std::isfinite(angle_first) ? angle_first : angle_last;
    const double a1 = std::isfinite(angle_last) ? angle_last : angle_first;
    const double d = Wrap(a1 - a0);
    for (int f = 0; f < n; ++f) {
      path.angle[f] = Wrap(a0 + d * f / std::max(1, n - 1));
      path.cost[f] = 1.0;
    }
    return path;
  }
  std::vector<int> chosen(n);
  for (int f = n - 1; f >= 0; --f) {
    chosen[f] = j;
    if (f > 0) j = from[f][j];
  }
  for (int f = 0; f < n; ++f) {
    const int i = chosen[f];
    path.cost[f] = cost[f][i];
    double offset = 0;
    const double cm = cost[f][(i + bins - 1) % bins], c0 = cost[f][i], cp = cost[f][(i + 1) % bins];
    const double curvature = cm - 2 * c0 + cp;
    if (curvature > 1e-12) offset = std::clamp(0.5 * (cm - cp) / curvature, -0.5, 0.5);
    path.angle[f] = Wrap(angle_of(i) + offset * step);
  }
  if (std::isfinite(angle_first)) path.angle[0] = Wrap(angle_first), path.cost[0] = 0;
  if (std::isfinite(angle_last)) path.angle[n - 1] = Wrap(angle_last), path.cost[n - 1] = 0;
  return path;
}

}  // namespace toonstyle::tracking
