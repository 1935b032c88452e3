// Relative bone angles, angle DTW and retrieval ranks (bone_angles.h).
#include "core/eval/bone_angles.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/motion/dtw.h"
#include "core/skeleton/bones.h"
#include "core/skeleton/joints.h"

namespace toonstyle::eval {
namespace {

// The relative angles are JointAngles' columns without the root and the
// trunk's absolute angle.
constexpr std::array<int, kNumRelativeAngles> kColumns = [] {
  std::array<int, kNumRelativeAngles> out{};
  int n = 0;
  for (int b = 1; b < kNumJoints; ++b) {
    if (b != Index(Joint::kSpine)) out[n++] = b;
  }
  return out;
}();

}  // namespace

Eigen::MatrixXd RelativeAngles(const Eigen::MatrixXd& postures) {
  const Eigen::MatrixXd all = JointAngles(postures);
  Eigen::MatrixXd out(postures.rows(), kNumRelativeAngles);
  for (int i = 0; i < kNumRelativeAngles; ++i) out.col(i) = all.col(kColumns[i]);
  return out;
}

Eigen::MatrixXd AngleFeatures(const Eigen::MatrixXd& postures) {
  const Eigen::MatrixXd a = RelativeAngles(postures);
  Eigen::MatrixXd out(a.rows(), 2 * kNumRelativeAngles);
  for (int i = 0; i < kNumRelativeAngles; ++i) {
    out.col(2 * i) = a.col(i).array().cos().matrix();
    out.col(2 * i + 1) = a.col(i).array().sin().matrix();
  }
  return out;
}

absl::StatusOr<AngleComparison> CompareAngles(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                              bool features) {
  const Eigen::MatrixXd fa = features ? a : AngleFeatures(a);
  const Eigen::MatrixXd fb = features ? b : AngleFeatures(b);
  absl::StatusOr<motion::DtwResult> d = motion::Dtw(fa, fb);
  if (!d.ok()) return d.status();
  AngleComparison out;
  out.dtw_cost = d->mean_cost;
  double sum = 0;
  for (const auto& [i, j] : d->path) {
    for (int k = 0; k < kNumRelativeAngles; ++k) {
      // The angle between two unit vectors, from their dot and cross products.
      const double c = fa(i, 2 * k) * fb(j, 2 * k) + fa(i, 2 * k + 1) * fb(j, 2 * k + 1);
      const double s = fa(i, 2 * k) * fb(j, 2 * k + 1) - fa(i, 2 * k + 1) * fb(j, 2 * k);
      sum += std::abs(std::atan2(s, c));
    }
  }
  out.error_deg = sum / static_cast<double>(d->path.size() * kNumRelativeAngles) * 180.0 / M_PI;
  return out;
}

int RetrievalRank(const std::vector<std::vector<double>>& costs, int target) {
  if (target < 0 || target >= static_cast<int>(costs.size()) || costs[target].empty()) return 0;
  auto best = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
  const double t = best(costs[target]);
  int rank = 1;
  for (int g = 0; g < static_cast<int>(costs.size()); ++g) {
    if (g != target && !costs[g].empty() && best(costs[g]) <= t) ++rank;
  }
  return rank;
}

}  // namespace toonstyle::eval
