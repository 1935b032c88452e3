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

Eigen::MatrixXd KeepContactsRoot(const Eigen::MatrixXd& postures,
                                 const Eigen::MatrixXd& source_postures,
                                 const Eigen::MatrixXd& source_root, double fps,
                                 double height, const ContactOptions& options) {
  const Eigen::Index n = postures.rows();
  Eigen::MatrixXd root = source_root;
  if (n == 0) return root;
  const ContactMask planted =
      DetectContacts(source_postures, source_root, fps, height, /*use_speed=*/true, options);
  // Horizontal: integrate the root's steps.
  for (Eigen::Index t = 1; t < n; ++t) {
    double step = 0;
    int feet = 0;
    for (int a = 0; a < 2; ++a) {
      if (!planted(t - 1, a) || !planted(t, a)) continue;
      const int j = kAnkles[a];
      step -= postures(t, 2 * j) - postures(t - 1, 2 * j);
      ++feet;
    }
    root(t, 0) = root(t - 1, 0) +
                 (feet > 0 ? step / feet : source_root(t, 0) - source_root(t - 1, 0));
  }
  // Vertical: the height correction on contact frames, interpolated between.
  Eigen::VectorXd corr = Eigen::VectorXd::Constant(n, std::nan(""));
  for (Eigen::Index t = 0; t < n; ++t) {
    double sum = 0;
    int feet = 0;
    for (int a = 0; a < 2; ++a) {
      if (!planted(t, a)) continue;
      const int j = kAnkles[a];
      sum += source_postures(t, 2 * j + 1) - postures(t, 2 * j + 1);
      ++feet;
    }
    if (feet > 0) corr(t) = sum / feet;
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
        const double w = static_cast<double>(t - a) / static_cast<double>(b - a);
        corr(t) = (1 - w) * corr(a) + w * corr(b);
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

}  // namespace toonstyle
