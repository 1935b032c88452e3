#include "core/tracking/overlay.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace toonstyle::tracking {
namespace {

// Green at `confident` and above, yellow halfway, red at 0 (BGR).
cv::Scalar ConfidenceColour(double c, double confident) {
  const double t = std::clamp(c / std::max(confident, 1e-9), 0.0, 1.0);
  const double r = t < 0.5 ? 255 : 255 * (1 - t) * 2;
  const double g = t < 0.5 ? 255 * t * 2 : 255;
  return cv::Scalar(0, g, r);
}

cv::Point Pixel(const Eigen::Vector2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
}

bool Finite(const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

}  // namespace

cv::Mat DrawTrackOverlay(const cv::Mat& frame, const SkeletonSequence& seq, int f,
                         const std::vector<Eigen::MatrixXd>* curves, bool keyframe,
                         const OverlayStyle& style) {
  cv::Mat out = frame.clone();
  if (curves != nullptr) {
    for (const Eigen::MatrixXd& c : *curves) {
      std::vector<cv::Point> poly;
      for (int i = 0; i < c.rows(); ++i) {
        const Eigen::Vector2d p = c.row(i).transpose();
        if (Finite(p)) poly.push_back(Pixel(p));
      }
      if (poly.size() >= 2) {
        cv::polylines(out, poly, false, cv::Scalar(255, 200, 0), std::max(1, style.thickness - 1),
                      cv::LINE_AA);
      }
    }
  }
  if (f < 0 || f >= seq.num_frames()) return out;
  if (style.draw_bones) {
    for (int j = 0; j < kNumJoints; ++j) {
      const int parent = kJointParents[j];
      if (parent < 0) continue;
      const Eigen::Vector2d a = seq.at(f, j), b = seq.at(f, parent);
      if (Finite(a) && Finite(b)) {
        cv::line(out, Pixel(a), Pixel(b), cv::Scalar(255, 255, 255), style.thickness, cv::LINE_AA);
      }
    }
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Vector2d p = seq.at(f, j);
    if (!Finite(p)) continue;
    const double c = seq.confidence.rows() > f ? seq.confidence(f, j) : 1.0;
    cv::circle(out, Pixel(p), style.point_radius, ConfidenceColour(c, style.confident), cv::FILLED,
               cv::LINE_AA);
    if (keyframe) {
      cv::circle(out, Pixel(p), style.point_radius + 3, cv::Scalar(255, 0, 255), 1, cv::LINE_AA);
    }
  }
  return out;
}

}  // namespace toonstyle::tracking
