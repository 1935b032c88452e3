// The plausibility gate (plausibility.h).
#include "core/eval/plausibility.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/skeleton/bones.h"

namespace toonstyle::eval {

Plausibility MeasurePlausibility(const Eigen::MatrixXd& postures, const Eigen::MatrixXd& root,
                                 double fps, const BodyProportion& reference,
                                 const PlausibilityOptions& options) {
  Plausibility out;
  const Eigen::Index n = postures.rows();
  if (n == 0) return out;
  const Eigen::VectorXd stretch = MaxBoneStretch(postures, reference);
  out.stretch = static_cast<double>((stretch.array() > options.stretch_limit).count()) /
                static_cast<double>(n);
  const double height = StandingHeight(reference);
  const double ground = GroundLevel(postures, root, options.contacts);
  const double band = options.skate_height * height;
  const int ankles[2] = {Index(Joint::kRAnkle), Index(Joint::kLAnkle)};
  double skate = 0;
  for (int j : ankles) {
    for (Eigen::Index t = 1; t < n; ++t) {
      const double h = std::max(root(t, 1) + postures(t, 2 * j + 1), root(t - 1, 1) + postures(t - 1, 2 * j + 1)) - ground;
      if (h >= band) continue;
      const double speed =
          std::abs((root(t, 0) + postures(t, 2 * j)) - (root(t - 1, 0) + postures(t - 1, 2 * j))) * fps;
      skate += speed * (2 - std::exp2(std::max(0.0, h) / band));
    }
  }
  out.skating = n > 1 ? skate / static_cast<double>(n - 1) : 0.0;
  const Eigen::Index window = std::max<Eigen::Index>(1, std::lround(options.drift_window_s * fps));
  if (n >= window) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (Eigen::Index s = 0; s + window <= n; s += std::max<Eigen::Index>(1, window / 2)) {
      double m = std::numeric_limits<double>::infinity();
      for (Eigen::Index t = s; t < s + window; ++t) {
        for (int j : ankles) m = std::min(m, root(t, 1) + postures(t, 2 * j + 1));
      }
      lo = std::min(lo, m);
      hi = std::max(hi, m);
    }
    out.drift = hi - lo;
  }
  return out;
}

bool PassesGate(const Plausibility& clip, const Plausibility& source,
                const PlausibilityOptions& options, std::string* why) {
  std::string reasons;
  auto fail = [&](const std::string& r) { absl::StrAppend(&reasons, reasons.empty() ? "" : "; ", r); };
  if (clip.stretch > source.stretch + options.stretch_margin)
    fail(absl::StrFormat("stretched bones in %.1f%% of frames (source %.1f%%)", 100 * clip.stretch,
                         100 * source.stretch));
  if (clip.skating > options.skate_factor * source.skating + options.skate_margin)
    fail(absl::StrFormat("foot skating %.3f/s (source %.3f/s)", clip.skating, source.skating));
  if (clip.drift > source.drift + options.drift_margin)
    fail(absl::StrFormat("ground drift %.3f (source %.3f)", clip.drift, source.drift));
  if (why != nullptr) *why = reasons;
  return reasons.empty();
}

}  // namespace toonstyle::eval
