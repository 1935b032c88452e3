// The quadratic Bezier limb model (limb_model.h).
#include "core/deform/limb_model.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace toonstyle::deform {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector2d R90(const Eigen::Vector2d& u) { return {-u.y(), u.x()}; }

// Roots of c2 t^2 + c1 t + c0 (degree dropping like SolveCubic).
int SolveQuadratic(double c2, double c1, double c0, double roots[2]) {
  const double scale = std::max(std::abs(c1), std::abs(c0));
  if (std::abs(c2) <= 1e-12 * scale || c2 == 0) {
    if (c1 == 0) return 0;
    roots[0] = -c0 / c1;
    return 1;
  }
  const double disc = c1 * c1 - 4 * c2 * c0;
  if (disc < 0) {
    // A double root blurred by rounding still counts (once).
    if (disc < -1e-12 * (c1 * c1 + std::abs(4 * c2 * c0))) return 0;
    roots[0] = -c1 / (2 * c2);
    return 1;
  }
  // No cancellation: q has the sign of c1 (Numerical Recipes 5.6).
  const double q = -0.5 * (c1 + std::copysign(std::sqrt(disc), c1));
  int n = 0;
  roots[n++] = q / c2;
  if (q != 0) roots[n++] = c0 / q;
  return n;
}

double Horner(double c3, double c2, double c1, double c0, double t) { return ((c3 * t + c2) * t + c1) * t + c0; }

// Runs of `inside` samples along p + s n, s in [-reach, reach] every `step`:
// the [start, end] (in s) of the run containing s = 0, or the nearest one.
// false when there is no run.
bool RunAround(const std::function<bool(const Eigen::Vector2d&)>& inside, const Eigen::Vector2d& p,
               const Eigen::Vector2d& n, double reach, double step, double* lo, double* hi) {
  const int k = static_cast<int>(std::ceil(reach / step));
  double best = std::numeric_limits<double>::infinity();
  bool found = false;
  int start = 0;
  bool in = false;
  for (int i = -k; i <= k + 1; ++i) {
    const bool now = i <= k && inside(p + i * step * n);
    if (now && !in) start = i;
    if (!now && in) {
      const double a = start * step, b = (i - 1) * step;
      const double d = a > 0 ? a : (b < 0 ? -b : 0.0);
      if (d < best) {
        best = d;
        *lo = a;
        *hi = b;
        found = true;
      }
    }
    in = now;
  }
  return found;
}

bool MaskAt(const cv::Mat& mask, const Eigen::Vector2d& x) {
  const int c = static_cast<int>(std::lround(x.x())), r = static_cast<int>(std::lround(x.y()));
  return c >= 0 && r >= 0 && c < mask.cols && r < mask.rows && mask.at<uint8_t>(r, c) > 127;
}

double Bilinear(const cv::Mat& mask, const Eigen::Vector2d& x) {
  const double fx = std::floor(x.x()), fy = std::floor(x.y());
  const int c = static_cast<int>(fx), r = static_cast<int>(fy);
  auto at = [&](int rr, int cc) {
    return (cc >= 0 && rr >= 0 && cc < mask.cols && rr < mask.rows) ? mask.at<uint8_t>(rr, cc) / 255.0 : 0.0;
  };
  const double ax = x.x() - fx, ay = x.y() - fy;
  return (1 - ay) * ((1 - ax) * at(r, c) + ax * at(r, c + 1)) + ay * ((1 - ax) * at(r + 1, c) + ax * at(r + 1, c + 1));
}

// Where the bilinear mask crosses 0.5 between s_in (inside) and s_out.
double RefineEdge(const cv::Mat& mask, const Eigen::Vector2d& p, const Eigen::Vector2d& n, double s_in, double s_out) {
  for (int i = 0; i < 20; ++i) {
    const double m = 0.5 * (s_in + s_out);
    (Bilinear(mask, p + m * n) >= 0.5 ? s_in : s_out) = m;
  }
  return 0.5 * (s_in + s_out);
}

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
}

// Eq. 10 solved for omega given fixed parameters: B(t) is affine in omega,
// B(t) = base(t) + c(t) [d, R90 d] omega with c = 2t(1-t), d = p2 - p0.
Omega FitOmegaToPoints(const Eigen::Vector2d& p0, const Eigen::Vector2d& p2, const std::vector<Eigen::Vector2d>& pts,
                       const std::vector<double>& ts, double w1_prior) {
  const Eigen::Vector2d d = p2 - p0, e = R90(d);
  double s11 = 0, b1 = 0, b2 = 0;
  for (size_t k = 0; k < pts.size(); ++k) {
    const double t = ts[k], c = 2 * t * (1 - t);
    const Eigen::Vector2d base = (1 - t) * (1 - t) * p0 + t * t * p2 + c * p0;
    const Eigen::Vector2d r = pts[k] - base;
    s11 += c * c * d.squaredNorm();  // [d, e] has orthogonal columns of equal length
    b1 += c * d.dot(r);
    b2 += c * e.dot(r);
  }
  const double lambda = w1_prior * s11;
  Omega w;
  w.w1 = (b1 + lambda * 0.5) / (s11 + lambda);
  w.w2 = s11 > 0 ? b2 / s11 : 0.0;
  return w;
}

}  // namespace

QuadBezier SpineOf(const Eigen::Vector2d& p0, const Eigen::Vector2d& p2, const Omega& omega) {
  QuadBezier b;
  b.p0 = p0;
  b.p2 = p2;
  b.p1 = p0 + omega.w1 * (p2 - p0) + omega.w2 * R90(p2 - p0);  // Eq. 10
  return b;
}

QuadBezier LimbSpine(const Eigen::MatrixXd& keypoints, int limb, const Omega& omega) {
  const int j = kLimbJoints[limb];
  return SpineOf(keypoints.row(kJointParents[j]).transpose(), keypoints.row(j).transpose(), omega);
}

int SolveCubic(double c3, double c2, double c1, double c0, double roots[3]) {
  const double scale = std::max({std::abs(c2), std::abs(c1), std::abs(c0)});
  int n = 0;
  if (std::abs(c3) <= 1e-8 * scale || c3 == 0) {
    // Nearly straight: the cubic term moves roots in [0, 1] by ~c3/scale;
    // the Newton polish below on the full cubic removes that.
    n = SolveQuadratic(c2, c1, c0, roots);
  } else {
    // t = x - a/3 gives x^3 + p x + q.
    const double a = c2 / c3, b = c1 / c3, c = c0 / c3;
    const double p = b - a * a / 3, q = 2 * a * a * a / 27 - a * b / 3 + c;
    const double disc = q * q / 4 + p * p * p / 27;
    if (disc > 0) {
      // One real root (Cardano); u chosen without cancellation.
      const double u = std::cbrt(-q / 2 - std::copysign(std::sqrt(disc), q));
      roots[n++] = (u != 0 ? u - p / (3 * u) : 0.0) - a / 3;
    } else if (p == 0) {
      roots[n++] = -a / 3;  // triple root
    } else {
      // Three real roots (trigonometric form).
      const double r = 2 * std::sqrt(-p / 3);
      const double arg = std::clamp(3 * q / (p * r), -1.0, 1.0);
      const double phi = std::acos(arg) / 3;
      for (int k = 0; k < 3; ++k) roots[n++] = r * std::cos(phi - 2 * M_PI * k / 3) - a / 3;
    }
  }
  for (int i = 0; i < n; ++i) {  // Newton polish, kept only when it helps
    for (int it = 0; it < 3; ++it) {
      const double f = Horner(c3, c2, c1, c0, roots[i]);
      const double df = (3 * c3 * roots[i] + 2 * c2) * roots[i] + c1;
      if (df == 0) break;
      const double t = roots[i] - f / df;
      if (!(std::abs(Horner(c3, c2, c1, c0, t)) < std::abs(f))) break;
      roots[i] = t;
    }
  }
  return n;
}

double ClosestParameter(const QuadBezier& bz, const Eigen::Vector2d& q, double* distance) {
  const Eigen::Vector2d a = bz.p0 - 2 * bz.p1 + bz.p2, b = bz.p1 - bz.p0, c = bz.p0 - q;
  // (B(t) - q) . B'(t) / 2 (Eq. 13-14).
  const double c3 = a.squaredNorm(), c2 = 3 * a.dot(b), c1 = 2 * b.squaredNorm() + a.dot(c), c0 = b.dot(c);
  double cand[8];
  int n = SolveCubic(c3, c2, c1, c0, cand);
  // The inflection points of the cubic too: a near-double root that
  // rounding pushed off the real line sits there.
  double infl[2];
  const int ni = SolveQuadratic(3 * c3, 2 * c2, c1, infl);
  for (int i = 0; i < ni; ++i) cand[n++] = infl[i];
  cand[n++] = 0.0;
  cand[n++] = 1.0;
  double best_t = 0, best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    double t = cand[i];
    if (!std::isfinite(t)) continue;
    t = std::clamp(t, 0.0, 1.0);
    for (int it = 0; it < 4 && t > 0 && t < 1; ++it) {  // safeguarded Newton on the derivative
      const double f = Horner(c3, c2, c1, c0, t), df = (3 * c3 * t + 2 * c2) * t + c1;
      if (!(df > 0)) break;
      const double next = std::clamp(t - f / df, 0.0, 1.0);
      if ((bz.At(next) - q).squaredNorm() > (bz.At(t) - q).squaredNorm()) break;
      t = next;
    }
    const double d2 = (bz.At(t) - q).squaredNorm();
    if (d2 < best) {
      best = d2;
      best_t = t;
    }
  }
  if (distance != nullptr) *distance = std::sqrt(best);
  return best_t;
}

bool LimbFitOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (sections < 2) return fail("sections must be at least 2");
  if (!(t_min >= 0 && t_min < t_max && t_max <= 1)) return fail("t_min, t_max must satisfy 0 <= t_min < t_max <= 1");
  if (min_sections < 2 || min_sections > sections) return fail("min_sections must be in [2, sections]");
  if (!(max_reach > 0 && max_reach <= 5)) return fail("max_reach must be in (0, 5]");
  if (!(max_abs_w2 > 0)) return fail("max_abs_w2 must be positive");
  if (!(w1_prior >= 0)) return fail("w1_prior must be non-negative");
  if (iterations < 1 || iterations > 100) return fail("iterations must be in [1, 100]");
  if (!(min_bone_length >= 0)) return fail("min_bone_length must be non-negative");
  return true;
}

absl::StatusOr<std::array<LimbFit, kNumLimbs>> FitLimbOmega(const Character& character,
                                                            const LimbFitOptions& options) {
  std::string err;
  if (!options.IsValid(&err)) return absl::InvalidArgumentError(absl::StrCat("LimbFitOptions: ", err));
  if (absl::Status s = ValidateCharacter(character); !s.ok()) return s;
  const Eigen::MatrixXd& rest = character.rest;
  // Nearest rest bone of every foreground pixel (0: background).
  cv::Mat bone(character.mask.size(), CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < bone.rows; ++r) {
    for (int c = 0; c < bone.cols; ++c) {
      if (character.mask.at<uint8_t>(r, c) <= 127) continue;
      const Eigen::Vector2d x(c, r);
      double best = std::numeric_limits<double>::infinity();
      for (int b = 1; b < kNumJoints; ++b) {
        const double d = SegmentDistance(x, rest.row(kJointParents[b]).transpose(), rest.row(b).transpose());
        if (d < best) {
          best = d;
          bone.at<uint8_t>(r, c) = static_cast<uint8_t>(b);
        }
      }
    }
  }
  std::array<LimbFit, kNumLimbs> out;
  for (int l = 0; l < kNumLimbs; ++l) {
    LimbFit& fit = out[l];
    const int j = kLimbJoints[l];
    const Eigen::Vector2d p0 = rest.row(kJointParents[j]).transpose(), p2 = rest.row(j).transpose();
    const double len = (p2 - p0).norm();
    if (len < options.min_bone_length) {
      fit.reason = absl::StrFormat("%s: bone %.1f px, shorter than min_bone_length %.1f", LimbName(l), len,
                                   options.min_bone_length);
      continue;
    }
    auto inside = [&](const Eigen::Vector2d& x) {
      const int c = static_cast<int>(std::lround(x.x())), r = static_cast<int>(std::lround(x.y()));
      return c >= 0 && r >= 0 && c < bone.cols && r < bone.rows && bone.at<uint8_t>(r, c) == j;
    };
    Omega w;
    std::vector<Eigen::Vector2d> mids;
    std::vector<double> ts;
    for (int iter = 0; iter < options.iterations; ++iter) {
      const QuadBezier spine = SpineOf(p0, p2, w);
      mids.clear();
      for (int k = 0; k < options.sections; ++k) {
        const double t = options.t_min + (options.t_max - options.t_min) * k / (options.sections - 1);
        const Eigen::Vector2d tan = spine.Tangent(t);
        if (tan.norm() < 1e-9) continue;
        const Eigen::Vector2d n = R90(tan.normalized()), x = spine.At(t);
        double lo = 0, hi = 0;
        if (RunAround(inside, x, n, options.max_reach * len, 0.25, &lo, &hi)) mids.push_back(x + 0.5 * (lo + hi) * n);
      }
      fit.sections = static_cast<int>(mids.size());
      if (fit.sections < options.min_sections) break;
      // Least squares with parameters re-assigned by closest point.
      ts.assign(mids.size(), 0.0);
      for (int inner = 0; inner < 10; ++inner) {
        const QuadBezier cur = SpineOf(p0, p2, w);
        for (size_t k = 0; k < mids.size(); ++k) ts[k] = ClosestParameter(cur, mids[k]);
        w = FitOmegaToPoints(p0, p2, mids, ts, options.w1_prior);
      }
    }
    if (fit.sections < options.min_sections) {
      fit.reason = absl::StrFormat("%s: %d of %d cross-sections found the limb (min_sections %d)", LimbName(l),
                                   fit.sections, options.sections, options.min_sections);
      continue;
    }
    if (!(std::abs(w.w2) <= options.max_abs_w2) || !(w.w1 > 0 && w.w1 < 1)) {
      fit.reason = absl::StrFormat("%s: fitted omega (%.3f, %.3f) outside w1 in (0, 1), |w2| <= %.2f",
                                   LimbName(l), w.w1, w.w2, options.max_abs_w2);
      continue;
    }
    const QuadBezier spine = SpineOf(p0, p2, w);
    double ss = 0;
    for (const Eigen::Vector2d& m : mids) {
      double d = 0;
      ClosestParameter(spine, m, &d);
      ss += d * d;
    }
    fit.omega = w;
    fit.measured = true;
    fit.rms_px = std::sqrt(ss / static_cast<double>(mids.size()));
  }
  return out;
}

absl::Status LimbOmegaKeys::Validate() const {
  for (int l = 0; l < kNumLimbs; ++l) {
    for (const auto& [frame, w] : keys[l]) {
      if (frame < 0)
        return absl::InvalidArgumentError(
            absl::StrCat("omega key of limb ", LimbName(l), ": negative frame ", frame));
      if (!std::isfinite(w.w1) || !std::isfinite(w.w2))
        return absl::InvalidArgumentError(
            absl::StrCat("omega key of limb ", LimbName(l), " at frame ", frame, ": not finite"));
    }
  }
  return absl::OkStatus();
}

Omega LimbOmegaKeys::At(int limb, double frame, const Omega& base) const {
  const std::map<int, Omega>& k = keys[limb];
  if (k.empty()) return base;
  if (frame <= k.begin()->first) return k.begin()->second;
  if (frame >= k.rbegin()->first) return k.rbegin()->second;
  auto hi = k.upper_bound(static_cast<int>(std::floor(frame)));  // first key after floor(frame)
  auto lo = std::prev(hi);
  const double a = (frame - lo->first) / static_cast<double>(hi->first - lo->first);
  return Omega{(1 - a) * lo->second.w1 + a * hi->second.w1, (1 - a) * lo->second.w2 + a * hi->second.w2};
}

LimbOmegas LimbOmegaKeys::At(double frame, const LimbOmegas& base) const {
  LimbOmegas out;
  for (int l = 0; l < kNumLimbs; ++l) out[l] = At(l, frame, base[l]);
  return out;
}

Eigen::VectorXd MaskWidthProfile(const cv::Mat& mask, const QuadBezier& spine, const Eigen::VectorXd& t,
                                 double max_reach) {
  Eigen::VectorXd w = Eigen::VectorXd::Constant(t.size(), kNaN);
  if (mask.empty() || mask.type() != CV_8UC1) return w;
  constexpr double kStep = 0.25;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    const Eigen::Vector2d tan = spine.Tangent(t(i));
    if (tan.norm() < 1e-9) continue;
    const Eigen::Vector2d n = R90(tan.normalized()), x = spine.At(t(i));
    double lo = 0, hi = 0;
    if (!RunAround([&](const Eigen::Vector2d& p) { return MaskAt(mask, p); }, x, n, max_reach, kStep, &lo, &hi))
      continue;
    w(i) = RefineEdge(mask, x, n, hi, hi + kStep) - RefineEdge(mask, x, n, lo, lo - kStep);
  }
  return w;
}

Eigen::VectorXd MeshWidthProfile(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::VectorXi& part,
                                 int part_id, const QuadBezier& spine, const Eigen::VectorXd& t, double max_reach) {
  Eigen::VectorXd w = Eigen::VectorXd::Constant(t.size(), kNaN);
  std::vector<Eigen::Index> tris;
  for (Eigen::Index f = 0; f < F.rows() && f < part.size(); ++f) {
    if (part(f) == part_id) tris.push_back(f);
  }
  std::vector<std::pair<double, double>> spans;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    const Eigen::Vector2d tan = spine.Tangent(t(i));
    if (tan.norm() < 1e-9) continue;
    const Eigen::Vector2d n = R90(tan.normalized()), x = spine.At(t(i));
    spans.clear();
    for (Eigen::Index f : tris) {
      const Eigen::Vector2d v[3] = {V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(),
                                    V.row(F(f, 2)).transpose()};
      const Eigen::Vector2d e1 = v[1] - v[0], e2 = v[2] - v[0];
      const double orient = e1.x() * e2.y() - e1.y() * e2.x();
      if (orient == 0) continue;
      double lo = -max_reach, hi = max_reach;
      // Inside edge (a, b): sign * cross(b - a, x + s n - a) >= 0, affine in s.
      for (int m = 0; m < 3 && lo < hi; ++m) {
        const Eigen::Vector2d a = v[m], e = v[(m + 1) % 3] - a;
        const double alpha = std::copysign(1.0, orient) * (e.x() * (x - a).y() - e.y() * (x - a).x());
        const double beta = std::copysign(1.0, orient) * (e.x() * n.y() - e.y() * n.x());
        if (beta > 0) lo = std::max(lo, -alpha / beta);
        else if (beta < 0) hi = std::min(hi, -alpha / beta);
        else if (alpha < 0) hi = lo;  // parallel and outside
      }
      if (lo < hi) spans.emplace_back(lo, hi);
    }
    if (spans.empty()) continue;
    std::sort(spans.begin(), spans.end());
    const double tol = 1e-7 * std::max(1.0, max_reach);
    double best = std::numeric_limits<double>::infinity();
    double cur_lo = spans[0].first, cur_hi = spans[0].second;
    auto consider = [&](double a, double b) {
      const double d = a > 0 ? a : (b < 0 ? -b : 0.0);
      if (d < best) {
        best = d;
        w(i) = b - a;
      }
    };
    for (size_t k = 1; k < spans.size(); ++k) {
      if (spans[k].first <= cur_hi + tol) {
        cur_hi = std::max(cur_hi, spans[k].second);
      } else {
        consider(cur_lo, cur_hi);
        cur_lo = spans[k].first;
        cur_hi = spans[k].second;
      }
    }
    consider(cur_lo, cur_hi);
  }
  return w;
}

}  // namespace toonstyle::deform
