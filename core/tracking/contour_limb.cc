#include "core/tracking/contour_limb.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/skeleton/joints.h"

namespace toonstyle::tracking {

const std::array<LimbBone, kNumLimbs>& LimbBones() {
  static const std::array<LimbBone, kNumLimbs> kBones = {{
      {"l_upper_arm", Index(Joint::kLShoulder), Index(Joint::kLElbow)},
      {"l_forearm", Index(Joint::kLElbow), Index(Joint::kLWrist)},
      {"r_upper_arm", Index(Joint::kRShoulder), Index(Joint::kRElbow)},
      {"r_forearm", Index(Joint::kRElbow), Index(Joint::kRWrist)},
      {"l_thigh", Index(Joint::kLHip), Index(Joint::kLKnee)},
      {"l_shin", Index(Joint::kLKnee), Index(Joint::kLAnkle)},
      {"r_thigh", Index(Joint::kRHip), Index(Joint::kRKnee)},
      {"r_shin", Index(Joint::kRKnee), Index(Joint::kRAnkle)},
  }};
  return kBones;
}

namespace {

cv::Vec3b Pixel(const cv::Mat& bgr, const Eigen::Vector2d& p) {
  const int x = std::clamp(static_cast<int>(std::lround(p.x())), 0, bgr.cols - 1);
  const int y = std::clamp(static_cast<int>(std::lround(p.y())), 0, bgr.rows - 1);
  return bgr.at<cv::Vec3b>(y, x);
}

bool Inside(const cv::Mat& m, const Eigen::Vector2d& p) {
  return p.x() >= 0 && p.y() >= 0 && p.x() <= m.cols - 1 && p.y() <= m.rows - 1;
}

double ColorDistance(const cv::Vec3b& a, const cv::Vec3b& b) {
  double d2 = 0;
  for (int i = 0; i < 3; ++i) d2 += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return std::sqrt(d2);
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

absl::StatusOr<LimbCurves> ProposeLimbCurves(const cv::Mat& bgr, const cv::Mat& foreground,
                                             const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                             const SplineBasis& basis,
                                             const ProposalOptions& options) {
  if (!a.allFinite() || !b.allFinite()) {
    return absl::InvalidArgumentError("ProposeLimbCurves: a joint of the bone is missing");
  }
  const double length = (b - a).norm();
  if (length < 2.0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("ProposeLimbCurves: bone of %.2f px is shorter than 2 px", length));
  }
  const Eigen::Vector2d d = (b - a) / length;
  const Eigen::Vector2d n(-d.y(), d.x());
  const int stations = std::max(2, options.stations);
  const double max_walk = std::max(2.0, options.max_half_width * length);
  std::array<std::vector<double>, 2> width;  // per side, NaN = found nothing
  std::vector<Eigen::Vector2d> base(stations);
  for (int i = 0; i < stations; ++i) {
    const double u = options.start + (options.end - options.start) * i / (stations - 1);
    base[i] = a + u * (b - a);
    // The limb colour at this station: the pixel on the bone.
    const cv::Vec3b axis = Pixel(bgr, base[i]);
    for (int c = 0; c < 2; ++c) {
      double found = std::nan("");
      for (double r = 1.0; r <= max_walk; r += 1.0) {
        const Eigen::Vector2d p = base[i] + kCurveSide[c] * r * n;
        if (!Inside(bgr, p)) {
          found = r;
          break;
        }
        const int px = static_cast<int>(std::lround(p.x())), py = static_cast<int>(std::lround(p.y()));
        if (foreground.at<unsigned char>(py, px) == 0 ||
            ColorDistance(bgr.at<cv::Vec3b>(py, px), axis) > options.color_threshold) {
          found = r;
          break;
        }
      }
      width[c].push_back(found);
    }
  }
  LimbCurves out;
  for (int c = 0; c < 2; ++c) {
    std::vector<double> valid;
    for (double w : width[c])
      if (std::isfinite(w)) valid.push_back(w);
    const double median = valid.empty() ? 0.15 * length : Median(valid);
    Eigen::MatrixXd poly(stations, 2);
    for (int i = 0; i < stations; ++i) {
      double w = width[c][i];
      if (!std::isfinite(w) || w > 1.6 * median) w = median;
      w = std::max(w, options.min_half_width);
      poly.row(i) = (base[i] + kCurveSide[c] * w * n).transpose();
    }
    out.control[c] = FitControlPoints(basis, poly);
  }
  return out;
}

LimbCurves CurvesFromOutline(const LimbAnnotation& limb, const Eigen::Vector2d& a,
                             const Eigen::Vector2d& b, const SplineBasis& basis) {
  const Eigen::Vector2d d = b - a;
  const Eigen::Vector2d n(-d.y(), d.x());
  std::array<Eigen::MatrixXd, 2> poly = limb.outline;
  double side0 = 0;
  for (int c = 0; c < 2; ++c) {
    Eigen::MatrixXd& p = poly[c];
    const Eigen::Vector2d first = p.row(0).transpose(), last = p.row(p.rows() - 1).transpose();
    if ((first - a).norm() + (last - b).norm() > (first - b).norm() + (last - a).norm()) {
      p = p.colwise().reverse().eval();
    }
    if (c == 0) side0 = (p.colwise().mean().transpose() - a).dot(n);
  }
  if (side0 < 0) std::swap(poly[0], poly[1]);
  LimbCurves out;
  for (int c = 0; c < 2; ++c) out.control[c] = FitControlPoints(basis, poly[c]);
  return out;
}

}  // namespace toonstyle::tracking
