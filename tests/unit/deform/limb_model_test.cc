// The quadratic Bezier limb model (core/deform/limb_model.h): the closed-form
// cubic and closest point against dense sampling, omega recovered from a
// drawn bent limb, omega keys, width profiles.
#include "core/deform/limb_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/deform/mesh.h"
#include "tests/unit/deform/limb_figure.h"

namespace toonstyle::deform {
namespace {

using ::testing::HasSubstr;

constexpr double kClosestRelTol = 1e-9;  // of the curve's scale
constexpr double kOmegaTol = 0.02;       // w2 of a drawn bend (pixel rounding of an 18 px stroke)
constexpr double kOmegaW1Tol = 0.1;      // w1 barely changes a shallow bend's shape (and has a prior at 0.5)
constexpr double kSpineGapPx = 1.0;      // fitted vs drawn spine, on ~90 px bones

// Minimum of |B(t) - q| by 10^4 samples, then golden-section refinement
// of the best bracket.
double DenseClosest(const QuadBezier& b, const Eigen::Vector2d& q) {
  constexpr int kN = 10000;
  int best = 0;
  double bd = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= kN; ++i) {
    const double d = (b.At(static_cast<double>(i) / kN) - q).norm();
    if (d < bd) {
      bd = d;
      best = i;
    }
  }
  double lo = std::max(0, best - 1) / static_cast<double>(kN), hi = std::min(kN, best + 1) / static_cast<double>(kN);
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 80; ++it) {
    const double m1 = hi - g * (hi - lo), m2 = lo + g * (hi - lo);
    if ((b.At(m1) - q).norm() < (b.At(m2) - q).norm()) hi = m2;
    else lo = m1;
  }
  return std::min(bd, (b.At(0.5 * (lo + hi)) - q).norm());
}

TEST(SolveCubic, KnownRootsIncludingDegenerateLeadingTerms) {
  double r[3];
  ASSERT_EQ(SolveCubic(1, -6, 11, -6, r), 3);  // (t-1)(t-2)(t-3)
  std::sort(r, r + 3);
  EXPECT_NEAR(r[0], 1, 1e-12);
  EXPECT_NEAR(r[1], 2, 1e-12);
  EXPECT_NEAR(r[2], 3, 1e-12);
  ASSERT_EQ(SolveCubic(2, 0, 0, -16, r), 1);  // t^3 = 8
  EXPECT_NEAR(r[0], 2, 1e-12);
  ASSERT_EQ(SolveCubic(1, -3, 3, -1, r), 1);  // triple root at 1
  EXPECT_NEAR(r[0], 1, 1e-5);
  ASSERT_EQ(SolveCubic(0, 1, -3, 2, r), 2);  // quadratic (t-1)(t-2)
  std::sort(r, r + 2);
  EXPECT_NEAR(r[0], 1, 1e-12);
  EXPECT_NEAR(r[1], 2, 1e-12);
  ASSERT_EQ(SolveCubic(1e-15, 0, 4, -2, r), 1);  // negligible cubic term: linear
  EXPECT_NEAR(r[0], 0.5, 1e-12);
  EXPECT_EQ(SolveCubic(0, 0, 0, 3, r), 0);
}

// 10^4 seeded random curves and points, a third of them degenerate
// (straight, P1 on an end point, P0 == P2, q on the curve).
TEST(ClosestParameter, MatchesDenseSamplingOnTenThousandRandomCases) {
  std::mt19937 rng(20121);
  std::uniform_real_distribution<double> u(-100, 100), t01(0, 1);
  int worse = 0;
  double worst_rel = 0;
  for (int trial = 0; trial < 10000; ++trial) {
    QuadBezier b;
    b.p0 = {u(rng), u(rng)};
    b.p2 = {u(rng), u(rng)};
    b.p1 = {u(rng), u(rng)};
    switch (trial % 9) {
      case 0: b.p1 = 0.5 * (b.p0 + b.p2); break;                       // straight: cubic -> lower degree
      case 1: b.p1 = b.p0 + t01(rng) * (b.p2 - b.p0); break;           // straight, uneven speed
      case 2: b.p1 = b.p0; break;
      case 3: b.p2 = b.p0; break;                                      // folded back on itself
      case 4: b.p1 = b.p0 + 1.7 * (b.p2 - b.p0); break;                // collinear, overshooting
      default: break;
    }
    Eigen::Vector2d q(u(rng), u(rng));
    if (trial % 7 == 0) q = b.At(t01(rng));
    double d = 0;
    const double t = ClosestParameter(b, q, &d);
    ASSERT_GE(t, 0);
    ASSERT_LE(t, 1);
    ASSERT_NEAR(d, (b.At(t) - q).norm(), 1e-12 * 200);
    const double scale = std::max({b.p0.norm(), b.p1.norm(), b.p2.norm(), q.norm(), 1.0});
    const double ref = DenseClosest(b, q);
    const double rel = (d - ref) / scale;  // > 0: we missed the minimum
    worst_rel = std::max(worst_rel, rel);
    if (rel > kClosestRelTol) {
      ++worse;
      ADD_FAILURE() << "trial " << trial << ": closed form " << d << " vs sampled " << ref;
      if (worse > 5) break;
    }
  }
  EXPECT_EQ(worse, 0);
  std::printf("closest point: worst (closed form - dense) / scale = %.3g\n", worst_rel);
}

TEST(SpineOf, OmegaIsRelativeToTheBone) {
  const Omega w{0.3, 0.25};
  const QuadBezier a = SpineOf({10, 20}, {110, 20}, w);
  EXPECT_NEAR((a.p1 - Eigen::Vector2d(40, 45)).norm(), 0, 1e-12);  // R90 (100, 0) = (0, 100)
  // A similarity of the bone moves the control point with it.
  const double ang = 0.7, s = 1.6;
  Eigen::Matrix2d m;
  m << std::cos(ang), -std::sin(ang), std::sin(ang), std::cos(ang);
  m *= s;
  const Eigen::Vector2d t(-5, 8);
  const QuadBezier b = SpineOf(m * a.p0 + t, m * a.p2 + t, w);
  EXPECT_NEAR((b.p1 - (m * a.p1 + t)).norm(), 0, 1e-12);
  EXPECT_NEAR((b.At(0.37) - (m * a.At(0.37) + t)).norm(), 0, 1e-12);
}

TEST(FitLimbOmega, RecoversTheBendOfDrawnLimbs) {
  LimbOmegas truth = StraightOmegas();
  truth[1] = {0.5, 0.2};    // l_wrist: left forearm bent up... or down in y
  truth[6] = {0.42, -0.15}; // r_knee: right thigh, apex off centre
  truth[3] = {0.55, -0.1};  // r_wrist
  const Character c = testing::DrawFigure(truth);
  absl::StatusOr<std::array<LimbFit, kNumLimbs>> fit = FitLimbOmega(c);
  ASSERT_TRUE(fit.ok()) << fit.status();
  for (int l = 0; l < kNumLimbs; ++l) {
    SCOPED_TRACE(LimbName(l));
    ASSERT_TRUE((*fit)[l].measured) << (*fit)[l].reason;
    EXPECT_NEAR((*fit)[l].omega.w2, truth[l].w2, kOmegaTol);
    EXPECT_NEAR((*fit)[l].omega.w1, truth[l].w1, kOmegaW1Tol);
    // The curve itself (what the subkeys follow): within a pixel of the drawn one.
    const QuadBezier want = LimbSpine(c.rest, l, truth[l]), got = LimbSpine(c.rest, l, (*fit)[l].omega);
    double gap = 0;
    for (int k = 0; k <= 100; ++k) {
      double d = 0;
      ClosestParameter(got, want.At(k / 100.0), &d);
      gap = std::max(gap, d);
    }
    EXPECT_LT(gap, kSpineGapPx);
    EXPECT_LT((*fit)[l].rms_px, 1.0);
    EXPECT_GE((*fit)[l].sections, 12);
  }
}

TEST(FitLimbOmega, AnUndrawnLimbFallsBackToStraightWithAReason) {
  const Character c = testing::DrawFigure(StraightOmegas(), /*skip_limb=*/1);
  absl::StatusOr<std::array<LimbFit, kNumLimbs>> fit = FitLimbOmega(c);
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_FALSE((*fit)[1].measured);
  EXPECT_THAT((*fit)[1].reason, HasSubstr("l_wrist"));
  EXPECT_THAT((*fit)[1].reason, HasSubstr("cross-sections"));
  EXPECT_EQ((*fit)[1].omega.w1, 0.5);
  EXPECT_EQ((*fit)[1].omega.w2, 0.0);
  EXPECT_TRUE((*fit)[0].measured);
  LimbFitOptions bad;
  bad.min_sections = 100;
  EXPECT_THAT(std::string(FitLimbOmega(c, bad).status().message()), HasSubstr("min_sections"));
}

TEST(LimbOmegaKeys, LinearBetweenKeysHeldAtTheEnds) {
  LimbOmegaKeys k;
  k.keys[2][10] = {0.5, 0.0};
  k.keys[2][20] = {0.3, 0.2};
  k.keys[2][40] = {0.3, -0.2};
  const Omega base{0.45, 0.05};
  EXPECT_DOUBLE_EQ(k.At(2, 0, base).w2, 0.0);   // before the first key
  EXPECT_DOUBLE_EQ(k.At(2, 15, base).w1, 0.4);  // halfway
  EXPECT_DOUBLE_EQ(k.At(2, 15, base).w2, 0.1);
  EXPECT_DOUBLE_EQ(k.At(2, 20, base).w2, 0.2);
  EXPECT_NEAR(k.At(2, 25, base).w2, 0.1, 1e-15);
  EXPECT_NEAR(k.At(2, 37.5, base).w2, -0.15, 1e-15);
  EXPECT_DOUBLE_EQ(k.At(2, 99, base).w2, -0.2);  // after the last
  EXPECT_DOUBLE_EQ(k.At(0, 15, base).w1, 0.45);  // a limb without keys
  const LimbOmegas all = k.At(15, StraightOmegas());
  EXPECT_DOUBLE_EQ(all[2].w2, 0.1);
  EXPECT_DOUBLE_EQ(all[5].w1, 0.5);
  EXPECT_TRUE(k.Validate().ok());
  k.keys[5][-3] = {0.5, 0};
  EXPECT_THAT(std::string(k.Validate().message()), HasSubstr("l_ankle"));
}

TEST(WidthProfile, MaskAndMeshMeasureTheDrawnStroke) {
  LimbOmegas w = StraightOmegas();
  w[1] = {0.5, 0.2};
  const Character c = testing::DrawFigure(w);
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(7, 0.2, 0.8);
  const QuadBezier spine = LimbSpine(c.rest, 1, w[1]);
  const Eigen::VectorXd mw = MaskWidthProfile(c.mask, spine, t, 60);
  absl::StatusOr<Mesh> mesh = MeshFromMask(c.mask, {});
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const Eigen::VectorXi parts = LabelParts(mesh->V, mesh->F, c.rest);
  const Eigen::VectorXd gw = MeshWidthProfile(mesh->V, mesh->F, parts, static_cast<int>(kLimbParts[1]), spine, t, 60);
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    // The stroke is kFigureLimbStroke px (+1 for the 8-connected pen's pixel
    // centres: the mask's edge lies half a pixel beyond them).
    EXPECT_NEAR(mw(i), testing::kFigureLimbStroke + 1, 1.5) << "t " << t(i);
    EXPECT_NEAR(gw(i), mw(i), 1.5) << "t " << t(i);
  }
  // Off the drawing: NaN.
  const QuadBezier away = SpineOf({5, 470}, {60, 470}, Omega{});
  EXPECT_TRUE(std::isnan(MaskWidthProfile(c.mask, away, t, 3)(3)));
}

}  // namespace
}  // namespace toonstyle::deform
