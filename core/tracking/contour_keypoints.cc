#include "core/tracking/contour_keypoints.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "core/skeleton/joints.h"

namespace toonstyle::tracking {
namespace {

Eigen::Vector2d Perp(const Eigen::Vector2d& d) { return {-d.y(), d.x()}; }

// Colour difference (BGR in [0, 1]) at which a pixel's weight halves.
constexpr double kRobustScale = 0.1;

// One Gauss-Newton pass of FitSimilarity on one level (scale = 2^level).
Similarity GaussNewton(const RegionTemplate& region, const cv::Mat& image, double scale,
                       Similarity s, int iterations) {
  const int n = static_cast<int>(region.points.rows());
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d x = region.points.row(i).transpose();
      const Eigen::Vector2d y = s.Apply(x) / scale;
      Eigen::Vector3d c, dx, dy;
      SampleColorImage(image, y.x(), y.y(), &c, &dx, &dy);
      const Eigen::Vector3d r = c - region.colors.row(i).transpose();
      const Eigen::Vector2d q = x - s.center;
      // d y / d (a, b, tx, ty), in full-resolution pixels.
      Eigen::Matrix<double, 2, 4> dp;
      dp << q.x(), -q.y(), 1, 0, q.y(), q.x(), 0, 1;
      Eigen::Matrix<double, 3, 2> gi;
      gi.col(0) = dx / scale;
      gi.col(1) = dy / scale;
      const Eigen::Matrix<double, 3, 4> J = gi * dp;
      // Cauchy weights (IRLS): pixels that do not match, such as another
      // part passing in front, lose their pull.
      const double w = 1.0 / (1.0 + r.squaredNorm() / (kRobustScale * kRobustScale));
      H += w * J.transpose() * J;
      g += w * J.transpose() * r;
    }
    // Damping keeps flat regions from running away.
    for (int k = 0; k < 4; ++k) H(k, k) += 1e-6 + 1e-3 * H(k, k);
    const Eigen::Vector4d delta = H.ldlt().solve(-g);
    if (!delta.allFinite()) break;
    s.a += delta(0);
    s.b += delta(1);
    s.t += delta.tail<2>();
    if (delta.tail<2>().norm() < 0.01 * scale) break;
  }
  return s;
}

}  // namespace

JointWeights SolveJointWeights(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2,
                               const Eigen::Vector2d& joint) {
  const Eigen::Vector2d d = p1 - p2;
  const double l2 = d.squaredNorm();
  if (l2 < 1e-12) return {};
  return {(joint - p2).dot(d) / l2, (joint - p2).dot(Perp(d)) / l2};
}

Eigen::Vector2d ApplyJointWeights(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2,
                                  const JointWeights& weights) {
  const Eigen::Vector2d d = p1 - p2;
  return p2 + weights.w * d + weights.v * Perp(d);
}

Eigen::Vector2d Similarity::Apply(const Eigen::Vector2d& x) const {
  const Eigen::Vector2d q = x - center;
  return Eigen::Vector2d(a * q.x() - b * q.y(), b * q.x() + a * q.y()) + center + t;
}

RegionTemplate MakeTemplate(const FrameFeatures& features, const Eigen::MatrixXd& all_points,
                            int max_samples) {
  RegionTemplate r;
  // Every k-th point: a few hundred samples fix four parameters well, and
  // the fit's cost is linear in them.
  const int stride = max_samples > 0 ? std::max<int>(1, (all_points.rows() + max_samples - 1) / max_samples) : 1;
  Eigen::MatrixXd points((all_points.rows() + stride - 1) / stride, 2);
  for (int i = 0, j = 0; i < all_points.rows(); i += stride, ++j) points.row(j) = all_points.row(i);
  r.points = points;
  r.colors.resize(points.rows(), 3);
  for (int i = 0; i < points.rows(); ++i) {
    Eigen::Vector3d c;
    SampleColor(features, points(i, 0), points(i, 1), &c, nullptr, nullptr);
    r.colors.row(i) = c.transpose();
  }
  if (points.rows() > 0) r.center = points.colwise().mean().transpose();
  return r;
}

Eigen::MatrixXd RegionAround(const cv::Mat& mask, const Eigen::MatrixXd& polyline, double radius,
                             int step) {
  step = std::max(1, step);
  Eigen::Vector2d lo = polyline.colwise().minCoeff().transpose().array() - radius;
  Eigen::Vector2d hi = polyline.colwise().maxCoeff().transpose().array() + radius;
  const int x0 = std::max(0, static_cast<int>(std::floor(lo.x())));
  const int y0 = std::max(0, static_cast<int>(std::floor(lo.y())));
  const int x1 = std::min(mask.cols - 1, static_cast<int>(std::ceil(hi.x())));
  const int y1 = std::min(mask.rows - 1, static_cast<int>(std::ceil(hi.y())));
  std::vector<Eigen::Vector2d> out;
  for (int y = y0; y <= y1; y += step) {
    for (int x = x0; x <= x1; x += step) {
      if (mask.at<unsigned char>(y, x) == 0) continue;
      const Eigen::Vector2d p(x, y);
      double best = (p - polyline.row(0).transpose()).norm();
      for (int i = 0; i + 1 < polyline.rows(); ++i) {
        const Eigen::Vector2d a = polyline.row(i).transpose(), b = polyline.row(i + 1).transpose();
        const Eigen::Vector2d d = b - a;
        const double t = d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
        best = std::min(best, (p - (a + t * d)).norm());
      }
      if (best <= radius) out.push_back(p);
    }
  }
  Eigen::MatrixXd m(out.size(), 2);
  for (size_t i = 0; i < out.size(); ++i) m.row(i) = out[i].transpose();
  return m;
}

double SimilarityError(const RegionTemplate& region, const FrameFeatures& frame,
                       const Similarity& s, int level) {
  const int n = static_cast<int>(region.points.rows());
  if (n == 0) return 0;
  level = std::clamp(level, 0, 2);
  const cv::Mat& image = level == 0 ? frame.color : frame.coarse[level - 1];
  const double scale = 1 << level;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d y = s.Apply(region.points.row(i).transpose()) / scale;
    Eigen::Vector3d c;
    SampleColorImage(image, y.x(), y.y(), &c, nullptr, nullptr);
    sum += (c - region.colors.row(i).transpose()).squaredNorm();
  }
  return std::sqrt(sum / (3.0 * n));
}

Similarity FitSimilarity(const RegionTemplate& region, const FrameFeatures& frame,
                         const Similarity& init, double* rms) {
  // The same map re-expressed around the template centre c:
  // R (x - c0) + c0 + t0 = R (x - c) + [R (c - c0) + c0 + t0 - c] + c.
  Similarity s = init;
  const Eigen::Vector2d q = region.center - init.center;
  s.center = region.center;
  s.t = Eigen::Vector2d(init.a * q.x() - init.b * q.y(), init.b * q.x() + init.a * q.y()) +
        init.center + init.t - region.center;
  if (region.points.rows() >= 3) {
    s = GaussNewton(region, frame.coarse[1], 4.0, s, 6);
    s = GaussNewton(region, frame.coarse[0], 2.0, s, 5);
    s = GaussNewton(region, frame.color, 1.0, s, 5);
  }
  if (rms) *rms = SimilarityError(region, frame, s);
  return s;
}

const std::vector<KinematicBone>& KinematicBones() {
  auto j = [](Joint x) { return Index(x); };
  static const auto* bones = new std::vector<KinematicBone>{
      {j(Joint::kNeck), j(Joint::kHead)},       {j(Joint::kLShoulder), j(Joint::kLElbow)},
      {j(Joint::kRShoulder), j(Joint::kRElbow)}, {j(Joint::kLHip), j(Joint::kLKnee)},
      {j(Joint::kRHip), j(Joint::kRKnee)},       {j(Joint::kLElbow), j(Joint::kLWrist)},
      {j(Joint::kRElbow), j(Joint::kRWrist)},    {j(Joint::kLKnee), j(Joint::kLAnkle)},
      {j(Joint::kRKnee), j(Joint::kRAnkle)},
  };
  return *bones;
}

namespace {

// The direction a bone's angle is taken against when it leaves the frame:
// the upper bone for forearms and shins, else the torso (pelvis -> neck).
std::pair<int, int> ReferenceOf(const KinematicBone& bone) {
  for (const KinematicBone& up : KinematicBones()) {
    if (up.distal == bone.proximal) return {up.proximal, up.distal};
  }
  return {Index(Joint::kPelvis), Index(Joint::kNeck)};
}

double AngleOf(const Eigen::Vector2d& d) { return std::atan2(d.y(), d.x()); }

}  // namespace

void ApplyKinematicPrior(const Eigen::MatrixXd& key_a, const Eigen::MatrixXd& key_b,
                         const std::vector<Eigen::VectorXd>& confidence,
                         std::vector<Eigen::MatrixXd>* points, const Eigen::Vector2d& frame_size) {
  auto finite = [](const Eigen::MatrixXd& p, int j) {
    return std::isfinite(p(j, 0)) && std::isfinite(p(j, 1));
  };
  auto inside = [&](const Eigen::Vector2d& q) {
    return !(frame_size.x() > 0) || (q.x() >= 0 && q.y() >= 0 && q.x() < frame_size.x() && q.y() < frame_size.y());
  };
  auto dir = [](const Eigen::MatrixXd& p, std::pair<int, int> b) -> Eigen::Vector2d {
    return (p.row(b.second) - p.row(b.first)).transpose();
  };
  const int T = static_cast<int>(points->size()) - 1;
  for (const KinematicBone& bone : KinematicBones()) {
    const std::pair<int, int> ref = ReferenceOf(bone), self = {bone.proximal, bone.distal};
    const bool has_ref = finite(key_a, ref.first) && finite(key_a, ref.second) &&
                         finite(key_b, ref.first) && finite(key_b, ref.second);
    if (!finite(key_a, bone.proximal) || !finite(key_a, bone.distal) ||
        !finite(key_b, bone.proximal) || !finite(key_b, bone.distal)) {
      continue;
    }
    const double la = (key_a.row(bone.distal) - key_a.row(bone.proximal)).norm();
    const double lb = (key_b.row(bone.distal) - key_b.row(bone.proximal)).norm();
    for (int f = 1; f < T; ++f) {
      Eigen::MatrixXd& p = (*points)[f];
      if (!finite(p, bone.proximal) || !finite(p, bone.distal)) continue;
      const Eigen::Vector2d root = p.row(bone.proximal).transpose();
      const Eigen::Vector2d d = p.row(bone.distal).transpose() - root;
      if (d.norm() <= 0) continue;  // no direction to keep
      const double tau = static_cast<double>(f) / T;
      const double bone_length = (1 - tau) * la + tau * lb;
      if (has_ref && finite(p, ref.first) && finite(p, ref.second)) {
        // The bone turned against its reference as between the keyframes;
        // where that puts the joint outside the frame, the image holds no
        // evidence of it, and this is the estimate.
        const double rel_a = std::remainder(AngleOf(dir(key_a, self)) - AngleOf(dir(key_a, ref)), 2 * M_PI);
        const double rel_b = std::remainder(AngleOf(dir(key_b, self)) - AngleOf(dir(key_b, ref)), 2 * M_PI);
        const double angle = AngleOf(dir(p, ref)) + rel_a + tau * std::remainder(rel_b - rel_a, 2 * M_PI);
        const Eigen::Vector2d q = root + bone_length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
        if (!inside(q)) {
          p.row(bone.distal) = q.transpose();
          continue;
        }
      }
      const double c = std::clamp(confidence[f](bone.distal), 0.0, 1.0);
      const double length = bone_length + c * (d.norm() - bone_length);
      p.row(bone.distal) = (root + length * d.normalized()).transpose();
    }
  }
}

}  // namespace toonstyle::tracking
