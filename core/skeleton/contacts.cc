// Foot contacts and the contact-keeping root (contacts.h).
#include "core/skeleton/contacts.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/skeleton/joints.h"

namespace toonstyle {
namespace {

constexpr int kAnkles[2] = {Index(Joint::kRAnkle), Index(Joint::kLAnkle)};

// World height of ankle a (0 right, 1 left) at frame f.
double AnkleY(const Eigen::MatrixXd& p, const Eigen::MatrixXd& root, Eigen::Index f, int a) {
  return root(f, 1) + p(f, 2 * kAnkles[a] + 1);
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

Eigen::VectorXd Smooth(const Eigen::VectorXd& x, double sigma) {
  if (!(sigma > 0) || x.size() < 2) return x;
  const int half = static_cast<int>(std::ceil(3 * sigma));
  Eigen::VectorXd out(x.size());
  for (Eigen::Index t = 0; t < x.size(); ++t) {
    double acc = 0, total = 0;
    for (int i = -half; i <= half; ++i) {
      const Eigen::Index s = t + i;
      if (s < 0 || s >= x.size()) continue;
      const double w = std::exp(-0.5 * i * i / (sigma * sigma));
      acc += w * x(s);
      total += w;
    }
    out(t) = acc / total;
  }
  return out;
}

}  // namespace

double GroundLevel(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                   const ContactOptions& options) {
  std::vector<double> low(static_cast<size_t>(postures.rows()));
  for (Eigen::Index f = 0; f < postures.rows(); ++f)
    low[f] = std::min(AnkleY(postures, root, f, 0), AnkleY(postures, root, f, 1));
  return Quantile(std::move(low), options.ground_quantile);
}

ContactMask DetectContacts(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                           double fps, double height, bool use_speed,
                           const ContactOptions& options) {
  const Eigen::Index n = postures.rows();
  ContactMask out = ContactMask::Constant(n, 2, false);
  if (n == 0) return out;
  const double ground = GroundLevel(postures, root, options);
  const double max_y = ground + options.height_tolerance * height;
  const double max_step = options.speed_tolerance * height / fps;
  for (int a = 0; a < 2; ++a) {
    const int j = kAnkles[a];
    for (Eigen::Index f = 0; f < n; ++f) {
      bool planted = AnkleY(postures, root, f, a) <= max_y;
      if (planted && use_speed && n > 1) {
        const Eigen::Index g = f == 0 ? 1 : f;
        const double dx = (root(g, 0) + postures(g, 2 * j)) - (root(g - 1, 0) + postures(g - 1, 2 * j));
        const double dy = AnkleY(postures, root, g, a) - AnkleY(postures, root, g - 1, a);
        planted = std::hypot(dx, dy) <= max_step;
      }
      out(f, a) = planted;
    }
  }
  return out;
}

Eigen::MatrixXd ContactWeights(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                               double fps, double height, const ContactOptions& options) {
  const Eigen::Index n = postures.rows();
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, 2);
  if (n == 0) return w;
  const double ground = GroundLevel(postures, root, options);
  const double band = options.height_tolerance * height;
  const double v0 = options.speed_tolerance * height;
  for (int a = 0; a < 2; ++a) {
    const int j = kAnkles[a];
    for (Eigen::Index f = 0; f < n; ++f) {
      const double h = std::max(0.0, AnkleY(postures, root, f, a) - ground);
      if (h >= band) continue;
      double v = 0;
      if (n > 1) {
        const Eigen::Index g = f == 0 ? 1 : f;
        const double dx = (root(g, 0) + postures(g, 2 * j)) - (root(g - 1, 0) + postures(g - 1, 2 * j));
        const double dy = AnkleY(postures, root, g, a) - AnkleY(postures, root, g - 1, a);
        v = std::hypot(dx, dy) * fps;
      }
      const double r2 = (v / v0) * (v / v0);
      w(f, a) = (2 - std::exp2(h / band)) / (1 + r2 * r2);
    }
  }
  return w;
}

Eigen::MatrixXd KeepContactsRoot(const Eigen::MatrixXd& postures,
                                 const Eigen::MatrixXd& source_postures,
                                 const Eigen::MatrixXd& source_root, double fps,
                                 double height, const ContactOptions& options) {
  const Eigen::Index n = postures.rows();
  Eigen::MatrixXd root = source_root;
  if (n == 0) return root;
  // How firmly each source foot is on the ground, frame by frame: a slow
  // foot at the ground dominates a fast one skimming over it.
  const Eigen::MatrixXd w = ContactWeights(source_postures, source_root, fps, height, options);
  // Horizontal: each step of the root is the weighted mean of what keeps
  // each foot moving over the ground as the source's did (a planted foot
  // stays planted; a foot the source let roll or slide does that, no more),
  // and of the source root's own step (weight kFreeWeight, which rules in
  // flight).
  constexpr double kFreeWeight = 0.005;
  for (Eigen::Index t = 1; t < n; ++t) {
    double num = kFreeWeight * (source_root(t, 0) - source_root(t - 1, 0)), den = kFreeWeight;
    for (int a = 0; a < 2; ++a) {
      const double wa = std::min(w(t - 1, a), w(t, a));
      if (wa <= 0) continue;
      const int j = kAnkles[a];
      const double src_step = (source_root(t, 0) + source_postures(t, 2 * j)) -
                              (source_root(t - 1, 0) + source_postures(t - 1, 2 * j));
      num += wa * (src_step - (postures(t, 2 * j) - postures(t - 1, 2 * j)));
      den += wa;
    }
    root(t, 0) = root(t - 1, 0) + num / den;
  }
  // Vertical: the height correction on frames with a foot firmly down
  // (weight >= 1/2), interpolated between them.
  Eigen::VectorXd corr = Eigen::VectorXd::Constant(n, std::nan(""));
  for (Eigen::Index t = 0; t < n; ++t) {
    double num = 0, den = 0;
    for (int a = 0; a < 2; ++a) {
      const int j = kAnkles[a];
      num += w(t, a) * (source_postures(t, 2 * j + 1) - postures(t, 2 * j + 1));
      den += w(t, a);
    }
    if (den >= 0.5) corr(t) = num / den;
  }
  std::vector<Eigen::Index> known;
  for (Eigen::Index t = 0; t < n; ++t) {
    if (!std::isnan(corr(t))) known.push_back(t);
  }
  if (known.empty()) {
    double sum = 0;
    for (Eigen::Index t = 0; t < n; ++t) {
      const double src = std::min(source_postures(t, 2 * kAnkles[0] + 1), source_postures(t, 2 * kAnkles[1] + 1));
      const double out = std::min(postures(t, 2 * kAnkles[0] + 1), postures(t, 2 * kAnkles[1] + 1));
      sum += src - out;
    }
    corr.setConstant(sum / static_cast<double>(n));
  } else {
    for (Eigen::Index t = 0; t < known.front(); ++t) corr(t) = corr(known.front());
    for (Eigen::Index t = known.back() + 1; t < n; ++t) corr(t) = corr(known.back());
    for (size_t i = 0; i + 1 < known.size(); ++i) {
      const Eigen::Index a = known[i], b = known[i + 1];
      for (Eigen::Index t = a + 1; t < b; ++t) {
        const double f = static_cast<double>(t - a) / static_cast<double>(b - a);
        corr(t) = (1 - f) * corr(a) + f * corr(b);
      }
    }
  }
  root.col(1) = source_root.col(1) + Smooth(corr, options.smooth_seconds * fps);
  // No foot below the source's ground: where the new posture reaches lower
  // than the source's between contacts (a deeper push-off), the body is
  // lifted instead (it jumps higher, as a stronger push would make it).
  const double ground = GroundLevel(source_postures, source_root, options);
  for (Eigen::Index t = 0; t < n; ++t) {
    const double low = root(t, 1) + std::min(postures(t, 2 * kAnkles[0] + 1), postures(t, 2 * kAnkles[1] + 1));
    if (low < ground) root(t, 1) += ground - low;
  }
  return root;
}

namespace {

// Two-bone IK in the image plane: the ankle moved to `target` (or as near as
// the leg reaches), the knee kept on its side, thigh and shin keeping their
// lengths.
void ReachWithLeg(Eigen::MatrixXd* p, Eigen::Index t, int hip_j, int knee_j, int ankle_j,
                  Eigen::Vector2d target) {
  const Eigen::Vector2d hip(p->coeff(t, 2 * hip_j), p->coeff(t, 2 * hip_j + 1));
  const Eigen::Vector2d knee(p->coeff(t, 2 * knee_j), p->coeff(t, 2 * knee_j + 1));
  const Eigen::Vector2d ankle(p->coeff(t, 2 * ankle_j), p->coeff(t, 2 * ankle_j + 1));
  const double l1 = (knee - hip).norm(), l2 = (ankle - knee).norm();
  Eigen::Vector2d d = target - hip;
  double dist = d.norm();
  if (l1 <= 0 || l2 <= 0 || dist <= 0) return;
  const double reach = l1 + l2, inner = std::abs(l1 - l2);
  if (dist > reach || dist < inner) {
    dist = std::clamp(dist, inner + 1e-9 * reach, reach * (1 - 1e-9));
    target = hip + d.normalized() * dist;
    d = target - hip;
  }
  const double along = (l1 * l1 - l2 * l2 + dist * dist) / (2 * dist);
  const double across = std::sqrt(std::max(0.0, l1 * l1 - along * along));
  const Eigen::Vector2d u = d / dist, perp(-u.y(), u.x());
  // The knee stays on the side of the hip-ankle line it was on.
  const Eigen::Vector2d a = ankle - hip, k = knee - hip;
  const double side = a.x() * k.y() - a.y() * k.x() >= 0 ? 1.0 : -1.0;
  const Eigen::Vector2d new_knee = hip + along * u + side * across * perp;
  (*p)(t, 2 * knee_j) = new_knee.x();
  (*p)(t, 2 * knee_j + 1) = new_knee.y();
  (*p)(t, 2 * ankle_j) = target.x();
  (*p)(t, 2 * ankle_j + 1) = target.y();
}

}  // namespace

Eigen::MatrixXd KeepFootClearance(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                                  const Eigen::MatrixXd& source_postures,
                                  const Eigen::MatrixXd& source_root, double fps, double height,
                                  const ContactOptions& options) {
  Eigen::MatrixXd out = postures;
  const Eigen::Index n = postures.rows();
  if (n == 0) return out;
  const Eigen::MatrixXd w = ContactWeights(source_postures, source_root, fps, height, options);
  const double src_ground = GroundLevel(source_postures, source_root, options);
  const double clearance = options.clearance * height;
  const int hips[2] = {Index(Joint::kRHip), Index(Joint::kLHip)};
  const int knees[2] = {Index(Joint::kRKnee), Index(Joint::kLKnee)};
  const double sigma = std::max(1e-9, options.smooth_seconds * fps);
  const int half = static_cast<int>(std::ceil(3 * sigma));
  for (int a = 0; a < 2; ++a) {
    const int j = kAnkles[a];
    // How far the ankle must rise on each swing frame...
    Eigen::VectorXd lift = Eigen::VectorXd::Zero(n);
    for (Eigen::Index t = 0; t < n; ++t) {
      if (w(t, a) >= 0.5) continue;  // on the ground in the source: the root handles it
      const double src_h = AnkleY(source_postures, source_root, t, a) - src_ground;
      const double need = src_ground + std::min(src_h, clearance);
      lift(t) = std::max(0.0, need - (root(t, 1) + out(t, 2 * j + 1)));
    }
    if (lift.maxCoeff() <= 0) continue;
    // ...as a smooth envelope (the largest Gaussian bump under which every
    // frame's need fits), so the fix adds no jitter to the leg's motion.
    Eigen::VectorXd envelope = Eigen::VectorXd::Zero(n);
    for (Eigen::Index t = 0; t < n; ++t) {
      if (lift(t) <= 0) continue;
      for (int i = -half; i <= half; ++i) {
        const Eigen::Index u = t + i;
        if (u < 0 || u >= n) continue;
        envelope(u) = std::max(envelope(u), lift(t) * std::exp(-0.5 * i * i / (sigma * sigma)));
      }
    }
    for (Eigen::Index t = 0; t < n; ++t) {
      if (envelope(t) <= 0 || w(t, a) >= 0.5) continue;
      ReachWithLeg(&out, t, hips[a], knees[a], j,
                   Eigen::Vector2d(out(t, 2 * j), out(t, 2 * j + 1) + envelope(t)));
    }
  }
  return out;
}

}  // namespace toonstyle
