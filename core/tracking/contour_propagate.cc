#include "core/tracking/contour_propagate.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace toonstyle::tracking {
namespace {

// RMS colour error added to twice the previous frame's before a region fit
// counts as lost.
constexpr double kLostMargin = 0.03;
// Half-size (px) of the translation search for a lost region.
constexpr double kSearchRadius = 96.0;

// The translation of `s` (rotation kept) within kSearchRadius px that
// matches the region best on the coarsest level (4 px steps, at most 200
// of the region's samples).
// Swing candidates of a limb about its anchor joint, degrees.
constexpr int kSwingDegrees = 40;
constexpr int kSwingStep = 5;

}  // namespace

Similarity SearchTranslation(const RegionTemplate& region, const FrameFeatures& frame,
                             const Similarity& s) {
  const int n = static_cast<int>(region.points.rows());
  const int stride = std::max(1, n / 200);
  const cv::Mat& image = frame.coarse[1];
  Similarity best = s;
  double best_error = std::numeric_limits<double>::infinity();
  for (double dy = -kSearchRadius; dy <= kSearchRadius; dy += 4.0) {
    for (double dx = -kSearchRadius; dx <= kSearchRadius; dx += 4.0) {
      Similarity c = s;
      c.t += Eigen::Vector2d(dx, dy);
      double e = 0;
      for (int i = 0; i < n; i += stride) {
        const Eigen::Vector2d y = c.Apply(region.points.row(i).transpose()) / 4.0;
        Eigen::Vector3d col;
        SampleColorImage(image, y.x(), y.y(), &col, nullptr, nullptr);
        e += (col - region.colors.row(i).transpose()).squaredNorm();
      }
      if (e < best_error) {
        best_error = e;
        best = c;
      }
    }
  }
  return best;
}

std::vector<Similarity> PropagateRegion(const RegionTemplate& region,
                                        const std::vector<const FrameFeatures*>& frames, int from,
                                        int to, const PropagationHints& hints,
                                        std::vector<double>* rms_out) {
  if (rms_out) rms_out->assign(frames.size(), 0.0);
  const int step = to >= from ? 1 : -1;
  const int span = std::abs(to - from);
  std::vector<Similarity> out(frames.size());
  Similarity prev, prev2;
  prev.center = prev2.center = region.center;
  out[from] = prev;
  double prev_rms = 0;  // the keyframe matches itself
  for (int f = from + step; f != to + step; f += step) {
    std::vector<Similarity> candidates = {prev, prev}, swings;
    candidates[1].a = 2 * prev.a - prev2.a;
    candidates[1].b = 2 * prev.b - prev2.b;
    candidates[1].t = 2 * prev.t - prev2.t;
    if (hints.body != nullptr && !hints.body->empty()) {
      // Moving with the body: the torso's displacement of the region's centre.
      candidates.push_back(prev);
      candidates.back().t = (*hints.body)[f].Apply(region.center) - region.center;
    }
    if (hints.anchors != nullptr && (*hints.anchors)[from].allFinite() &&
        (*hints.anchors)[f].allFinite()) {
      // Swinging about the joint it hangs from (tracked by its parent):
      // the previous rotation and scale turned by -40..40 degrees about
      // the anchor's new position.
      const Eigen::Vector2d key = (*hints.anchors)[from], now = (*hints.anchors)[f];
      swings.reserve(2 * kSwingDegrees / kSwingStep + 1);
      const double scale = std::hypot(prev.a, prev.b), angle = std::atan2(prev.b, prev.a);
      for (int deg = -kSwingDegrees; deg <= kSwingDegrees; deg += kSwingStep) {
        Similarity c = prev;
        const double phi = angle + deg * M_PI / 180.0;
        c.a = scale * std::cos(phi);
        c.b = scale * std::sin(phi);
        const Eigen::Vector2d q = region.center - key;
        c.t = Eigen::Vector2d(c.a * q.x() - c.b * q.y(), c.b * q.x() + c.a * q.y()) + now - region.center;
        swings.push_back(c);
      }
    }
    if (f == from + step && hints.end_shift.allFinite() && span > 0) {
      candidates.push_back(prev);
      candidates.back().t = hints.end_shift * (static_cast<double>(std::abs(f - from)) / span);
    }
    auto best_of = [&](const std::vector<Similarity>& list) {
      int best = 0;
      double best_error = std::numeric_limits<double>::infinity();
      for (int i = 0; i < static_cast<int>(list.size()); ++i) {
        const double e = SimilarityError(region, *frames[f], list[i], 1);
        if (e < best_error) {
          best_error = e;
          best = i;
        }
      }
      return list[best];
    };
    double rms = 0;
    Similarity fit = FitSimilarity(region, *frames[f], best_of(candidates), &rms);
    // The best swing is kept only if it still matches better once fitted.
    if (!swings.empty()) {
      double swing_rms = 0;
      const Similarity swing = FitSimilarity(region, *frames[f], best_of(swings), &swing_rms);
      if (swing_rms < rms) {
        fit = swing;
        rms = swing_rms;
      }
    }
    // Lost (the colours match much worse than on the previous frame, as in
    // a fast jump): search translations on the coarsest level and refit.
    if (hints.search && rms > 2.0 * prev_rms + kLostMargin) {
      double search_rms = 0;
      const Similarity found =
          FitSimilarity(region, *frames[f], SearchTranslation(region, *frames[f], fit), &search_rms);
      if (search_rms < rms) {
        fit = found;
        rms = search_rms;
      }
    }
    prev_rms = rms;
    if (rms_out) (*rms_out)[f] = rms;
    prev2 = prev;
    prev = fit;
    out[f] = prev;
  }
  return out;
}

double FitQuality(double rms) {
  const double r = rms / 0.1;
  return 1.0 / (1.0 + r * r);
}

}  // namespace toonstyle::tracking
