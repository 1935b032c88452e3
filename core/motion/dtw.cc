#include "core/motion/dtw.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"

namespace toonstyle::motion {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

absl::Status CheckClip(const Eigen::MatrixXd& m, const char* name) {
  if (m.rows() == 0 || m.cols() == 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("DTW: clip %s is empty (%d by %d)", name, m.rows(),
                        m.cols()));
  }
  if (m.cols() % 2 != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "DTW: clip %s has %d columns; expected x,y pairs (2 per joint)", name,
        m.cols()));
  }
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      if (!std::isfinite(m(i, c))) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "DTW: clip %s frame %d column %d (joint %d) is not finite", name,
            i, c, c / 2));
      }
    }
  }
  return absl::OkStatus();
}

// Allowed column range [lo[i], hi[i]] of each row. Without a band every row
// spans all columns. With one, row i is centred on the scaled diagonal
// c_i = i (m-1)/(n-1); hi[i] is then raised to lo[i+1] - 1 where the slope
// would otherwise leave a gap, so a monotone path always exists.
void BandRows(int n, int m, int band, std::vector<int>* lo,
              std::vector<int>* hi) {
  lo->assign(n, 0);
  hi->assign(n, m - 1);
  if (band < 0 || n == 1 || m == 1) return;
  const double slope = static_cast<double>(m - 1) / (n - 1);
  for (int i = 0; i < n; ++i) {
    const double c = i * slope;
    (*lo)[i] = std::clamp(static_cast<int>(std::floor(c - band + 1e-9)), 0,
                          m - 1);
    (*hi)[i] = std::clamp(static_cast<int>(std::ceil(c + band - 1e-9)), 0,
                          m - 1);
  }
  (*hi)[n - 1] = m - 1;
  for (int i = 0; i + 1 < n; ++i) {
    (*hi)[i] = std::max((*hi)[i], std::min((*lo)[i + 1] - 1, m - 1));
  }
}

}  // namespace

double FrameCost(const Eigen::MatrixXd& a, int i, const Eigen::MatrixXd& b,
                 int j) {
  const Eigen::Index joints = a.cols() / 2;
  double sum = 0.0;
  for (Eigen::Index k = 0; k < joints; ++k) {
    const double dx = a(i, 2 * k) - b(j, 2 * k);
    const double dy = a(i, 2 * k + 1) - b(j, 2 * k + 1);
    sum += std::sqrt(dx * dx + dy * dy);
  }
  return sum / static_cast<double>(joints);
}

absl::StatusOr<DtwResult> Dtw(const Eigen::MatrixXd& a,
                              const Eigen::MatrixXd& b,
                              const DtwOptions& options) {
  if (absl::Status s = CheckClip(a, "a"); !s.ok()) return s;
  if (absl::Status s = CheckClip(b, "b"); !s.ok()) return s;
  if (a.cols() != b.cols()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "DTW: clip a has %d columns but clip b has %d", a.cols(), b.cols()));
  }
  if (options.band < -1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "DTW: band is %d; use -1 (none) or a radius >= 0", options.band));
  }
  const int n = static_cast<int>(a.rows());
  const int m = static_cast<int>(b.rows());
  if (static_cast<int64_t>(n) * m > kMaxDtwCells) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "DTW: %d x %d frames is %d cells, over the limit of %d; shorten or "
        "subsample the clips",
        n, m, static_cast<int64_t>(n) * m, kMaxDtwCells));
  }
  std::vector<int> lo, hi;
  BandRows(n, m, options.band, &lo, &hi);

  // D(i, j): least summed cost of a path from (0, 0) to (i, j).
  Eigen::MatrixXd d = Eigen::MatrixXd::Constant(n, m, kInf);
  for (int i = 0; i < n; ++i) {
    for (int j = lo[i]; j <= hi[i]; ++j) {
      double best;
      if (i == 0 && j == 0) {
        best = 0.0;
      } else {
        best = kInf;
        if (i > 0 && j > 0) best = std::min(best, d(i - 1, j - 1));
        if (i > 0) best = std::min(best, d(i - 1, j));
        if (j > 0) best = std::min(best, d(i, j - 1));
      }
      d(i, j) = best + FrameCost(a, i, b, j);
    }
  }

  if (!std::isfinite(d(n - 1, m - 1))) {  // BandRows guarantees a path
    return absl::InternalError(absl::StrFormat(
        "DTW: no warping path within band %d for %d x %d frames",
        options.band, n, m));
  }
  DtwResult result;
  result.total_cost = d(n - 1, m - 1);
  int i = n - 1, j = m - 1;
  result.path.emplace_back(i, j);
  while (i > 0 || j > 0) {
    // Candidates in order of preference on ties: diagonal, a step back in a,
    // a step back in b. The first existing one is the fallback, so every
    // iteration moves towards (0, 0).
    const std::pair<int, int> steps[3] = {{i - 1, j - 1}, {i - 1, j},
                                          {i, j - 1}};
    int bi = -1, bj = -1;
    double best = kInf;
    for (const auto& [si, sj] : steps) {
      if (si < 0 || sj < 0) continue;
      if (bi < 0 || d(si, sj) < best) best = d(si, sj), bi = si, bj = sj;
    }
    i = bi, j = bj;
    result.path.emplace_back(i, j);
  }
  std::reverse(result.path.begin(), result.path.end());
  result.mean_cost =
      result.total_cost / static_cast<double>(result.path.size());
  return result;
}

absl::StatusOr<double> MeanJointError(
    const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
    const std::vector<std::pair<int, int>>& path) {
  if (path.empty()) {
    return absl::InvalidArgumentError("MeanJointError: the path is empty");
  }
  if (a.cols() != b.cols() || a.cols() == 0 || a.cols() % 2 != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "MeanJointError: column counts %d and %d must be equal, even and "
        "positive",
        a.cols(), b.cols()));
  }
  double sum = 0.0;
  for (size_t p = 0; p < path.size(); ++p) {
    const auto [i, j] = path[p];
    if (i < 0 || i >= a.rows() || j < 0 || j >= b.rows()) {
      return absl::OutOfRangeError(absl::StrFormat(
          "MeanJointError: path step %d is (%d, %d) but the clips have %d and "
          "%d frames",
          p, i, j, a.rows(), b.rows()));
    }
    sum += FrameCost(a, i, b, j);
  }
  return sum / static_cast<double>(path.size());
}

std::vector<std::pair<int, int>> AlignedPairs(
    const std::vector<std::pair<int, int>>& path) {
  std::vector<std::pair<int, int>> pairs;
  size_t start = 0;
  while (start < path.size()) {
    size_t end = start;
    while (end + 1 < path.size() && path[end + 1].first == path[start].first) {
      ++end;
    }
    pairs.push_back(path[start + (end - start) / 2]);
    start = end + 1;
  }
  return pairs;
}

absl::StatusOr<Eigen::MatrixXd> ResampleOnto(
    const Eigen::MatrixXd& b, const std::vector<std::pair<int, int>>& path) {
  if (path.empty()) {
    return absl::InvalidArgumentError("ResampleOnto: the path is empty");
  }
  const std::vector<std::pair<int, int>> pairs = AlignedPairs(path);
  Eigen::MatrixXd out(static_cast<Eigen::Index>(pairs.size()), b.cols());
  for (size_t p = 0; p < pairs.size(); ++p) {
    const int j = pairs[p].second;
    if (j < 0 || j >= b.rows()) {
      return absl::OutOfRangeError(absl::StrFormat(
          "ResampleOnto: frame %d of b is out of range (b has %d frames)", j,
          b.rows()));
    }
    out.row(static_cast<Eigen::Index>(p)) = b.row(j);
  }
  return out;
}

}  // namespace toonstyle::motion
