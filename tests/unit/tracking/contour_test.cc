// Contour tracker (issue 9): the spline, each energy term on synthetic
// frames where the answer is known (a limb translated by known amounts is
// tracked to them from a wrong initial guess), Eq. 2-3 under similarities,
// the similarity region fit, the curve proposal on a drawn limb, and the
// tracker end to end on a synthetic clip.
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/skeleton/joints.h"
#include "core/tracking/contour_energy.h"
#include "core/tracking/contour_image.h"
#include "core/tracking/contour_keypoints.h"
#include "core/tracking/contour_limb.h"
#include "core/tracking/contour_spline.h"
#include "core/tracking/contour_tracker.h"

namespace toonstyle::tracking {
namespace {

constexpr double kSubPixel = 0.5;  // px: a tracked curve counts as found
// px: the edge term finds the outline's outer side (the stronger step, to
// the background), 1 px beyond its centre where TrueCurves puts the truth.
constexpr double kEdgeOffset = 1.25;
constexpr double kProposalTolerance = 2.0;  // px: proposal vs drawn edge

// A limb of half-width `hw` from `a` to `b` on a grey background: colour
// varying along it (so that motion along the limb is visible), a 2 px
// black outline on its long sides.
void DrawLimb(cv::Mat* img, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double hw) {
  const Eigen::Vector2d d = (b - a).normalized();
  const Eigen::Vector2d n(-d.y(), d.x());
  const double len = (b - a).norm();
  for (int y = 0; y < img->rows; ++y) {
    for (int x = 0; x < img->cols; ++x) {
      const Eigen::Vector2d p(x, y);
      const double u = (p - a).dot(d), v = (p - a).dot(n);
      if (u < 0 || u > len || std::abs(v) > hw) continue;
      auto& px = img->at<cv::Vec3b>(y, x);
      if (std::abs(v) > hw - 2) {
        px = cv::Vec3b(20, 20, 20);
      } else {
        const double t = u / len;
        const double stripe = 40 * std::sin(12 * M_PI * t);  // scales with the limb
        px = cv::Vec3b(static_cast<uchar>(60 + 150 * t + stripe), 110,
                       static_cast<uchar>(200 - 120 * t - stripe));
      }
    }
  }
}

cv::Mat Background(int w, int h) { return cv::Mat(h, w, CV_8UC3, cv::Scalar(215, 225, 205)); }

// The limb's curves at the centre of its outline.
LimbCurves TrueCurves(const SplineBasis& basis, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      double hw) {
  const Eigen::Vector2d d = (b - a).normalized();
  const Eigen::Vector2d n(-d.y(), d.x());
  LimbCurves c;
  for (int k = 0; k < 2; ++k) {
    Eigen::MatrixXd poly(2, 2);
    const double side = kCurveSide[k] * (hw - 1.0);
    poly.row(0) = (a + 0.1 * (b - a) + side * n).transpose();
    poly.row(1) = (a + 0.9 * (b - a) + side * n).transpose();
    c.control[k] = FitControlPoints(basis, poly);
  }
  return c;
}

LimbCurves Shift(const LimbCurves& c, const Eigen::Vector2d& t) {
  LimbCurves out = c;
  for (int k = 0; k < 2; ++k) out.control[k].rowwise() += t.transpose();
  return out;
}

// Mean distance of the control points; across_only: their y distance (for
// a horizontal limb, where motion along the limb is invisible to the edge
// term and the color penalty).
double MeanError(const LimbCurves& c, const LimbCurves& truth, bool across_only = false) {
  double e = 0;
  int n = 0;
  for (int k = 0; k < 2; ++k) {
    for (int i = 0; i < c.control[k].rows(); ++i, ++n)
      e += across_only ? std::abs(c.control[k](i, 1) - truth.control[k](i, 1))
                       : (c.control[k].row(i) - truth.control[k].row(i)).norm();
  }
  return e / n;
}

// Frames 0..T of a limb moved by offsets[f]; keyframes exact, frames in
// between initialised by linear interpolation of the keyframe offsets.
struct Synthetic {
  SplineBasis basis = MakeCatmullRomBasis(5, 16);
  std::vector<FrameFeatures> features;
  std::vector<LimbCurves> truth;
  IntervalProblem problem;

  Synthetic(const std::vector<Eigen::Vector2d>& offsets, const Eigen::Vector2d& a,
            const Eigen::Vector2d& b, double hw) {
    const int T = static_cast<int>(offsets.size()) - 1;
    const LimbCurves base = TrueCurves(basis, a, b, hw);
    for (int f = 0; f <= T; ++f) {
      cv::Mat img = Background(160, 120);
      DrawLimb(&img, a + offsets[f], b + offsets[f], hw);
      features.push_back(ComputeFeatures(img));
      truth.push_back(Shift(base, offsets[f]));
    }
    problem.basis = &basis;
    for (int f = 0; f <= T; ++f) {
      problem.frames.push_back(&features[f]);
      const double tau = static_cast<double>(f) / T;
      problem.curves.push_back(Shift(base, (1 - tau) * offsets[0] + tau * offsets[T]));
    }
  }
  double InteriorError(bool across_only = false) const {
    double e = 0;
    const int T = static_cast<int>(truth.size()) - 1;
    for (int f = 1; f < T; ++f) e += MeanError(problem.curves[f], truth[f], across_only);
    return e / (T - 1);
  }
};

// Only the named term, plus the shape terms, which alone cannot move a
// translated curve (they are translation invariant) but keep the two curves
// a limb's width apart.
EnergyOptions OnlyTerm(const std::string& term) {
  EnergyOptions o;
  o.shape_weight = 0.1;
  o.keyframe_shape_weight = 1.0;  // keeps the width: one curve per edge
  o.edge_weight = term == "edge" ? 1.0 : 0.0;
  o.appearance_weight = term == "appearance" ? 1.0 : 0.0;
  o.sketch_weight = term == "sketch" ? 1.0 : 0.0;
  o.color_weight = term == "color" ? 1.0 : 0.0;
  o.sketch = term == "sketch";
  o.color_penalty = term == "color";
  o.max_iterations = 30;
  return o;
}

TEST(ContourSpline, PassesThroughControlPointsAndRefitsItsOwnSamples) {
  const SplineBasis basis = MakeCatmullRomBasis(5, 9);  // sample 2k at control k
  Eigen::MatrixXd P(5, 2);
  P << 0, 0, 10, 3, 20, -2, 30, 5, 40, 1;
  const Eigen::MatrixXd X = basis.B * P;
  for (int k = 0; k < 5; ++k) EXPECT_LT((X.row(2 * k) - P.row(k)).norm(), 1e-9) << k;
  // A straight line's samples are evenly spaced, so a refit recovers it.
  Eigen::MatrixXd line(5, 2);
  for (int k = 0; k < 5; ++k) line.row(k) << 10.0 * k, 2.0 * k;
  const SplineBasis fine = MakeCatmullRomBasis(5, 16);
  const Eigen::MatrixXd refit = FitControlPoints(fine, fine.B * line);
  EXPECT_LT((refit - line).norm(), 1e-6);
  // Normals of curve 0 point to +n of its direction.
  const Eigen::MatrixXd N = SampleNormals(fine, line, +1.0);
  const Eigen::Vector2d d = Eigen::Vector2d(10, 2).normalized();
  EXPECT_NEAR(N(3, 0), -d.y(), 1e-9);
  EXPECT_NEAR(N(3, 1), d.x(), 1e-9);
}

// A horizontal limb moving up and down (across itself) by known amounts:
// the edge term and the color penalty see motion across the curve.
TEST(ContourEnergy, EachTermTracksATranslationAcrossTheLimb) {
  // Within the edge term's basin (the outline's width and its blur) from
  // the initial guess; the colour terms start on a coarser level.
  const std::vector<Eigen::Vector2d> offsets = {{0, 0}, {0, 2.5}, {0, 3}, {0, -1}, {0, 2}, {0, 0}};
  for (const std::string term : {"edge", "appearance", "sketch", "color"}) {
    Synthetic s(offsets, {30, 55}, {130, 55}, 10);
    const double before = s.InteriorError(true);
    const EnergyOptions o = OnlyTerm(term);
    const double e0 = EvaluateEnergy(o, s.problem);
    const IntervalSummary summary = SolveInterval(o, &s.problem);
    EXPECT_GT(before, 2.0) << term;  // the initial guess is wrong
    const double tolerance = term == "edge" ? kEdgeOffset : kSubPixel;
    EXPECT_LT(s.InteriorError(true), tolerance) << term << " from " << before;
    EXPECT_LE(summary.final_cost, e0) << term;
    EXPECT_NEAR(summary.initial_cost, e0, 1e-9 * (1 + e0)) << term;
  }
}

// A diagonal limb moving in both directions: the colour terms (appearance,
// sketch ribbon) also see motion along the limb (its colours vary along it).
TEST(ContourEnergy, ColourTermsTrackATranslationInBothDirections) {
  const std::vector<Eigen::Vector2d> offsets = {{0, 0}, {5, 3}, {2, 6}, {-3, 4}, {1, 1}};
  for (const std::string term : {"appearance", "sketch"}) {
    Synthetic s(offsets, {40, 30}, {120, 90}, 9);
    const double before = s.InteriorError();
    SolveInterval(OnlyTerm(term), &s.problem);
    EXPECT_GT(before, 3.0) << term;
    EXPECT_LT(s.InteriorError(), kSubPixel) << term << " from " << before;
  }
}

TEST(ContourEnergy, AllTermsTogetherTrackTheTranslation) {
  const std::vector<Eigen::Vector2d> offsets = {{0, 0}, {3, 2}, {6, 5}, {2, 8}, {0, 4}, {-2, 1}, {0, 0}};
  Synthetic s(offsets, {40, 40}, {120, 75}, 10);
  const double before = s.InteriorError();
  EnergyOptions o;
  o.max_iterations = 30;
  SolveInterval(o, &s.problem);
  EXPECT_GT(before, 3.0);
  EXPECT_LT(s.InteriorError(), kSubPixel) << "from " << before;
}

TEST(ContourKeypoints, JointFromCalibrationPointsFollowsSimilarities) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-100, 100), ang(-M_PI, M_PI), sc(0.5, 2.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector2d p1(u(rng), u(rng)), p2(u(rng), u(rng)), joint(u(rng), u(rng));
    if ((p1 - p2).norm() < 1.0) continue;
    const JointWeights w = SolveJointWeights(p1, p2, joint);
    EXPECT_LT((ApplyJointWeights(p1, p2, w) - joint).norm(), 1e-9);
    Similarity s;
    const double th = ang(rng), k = sc(rng);
    s.a = k * std::cos(th);
    s.b = k * std::sin(th);
    s.t = Eigen::Vector2d(u(rng), u(rng));
    const Eigen::Vector2d moved = ApplyJointWeights(s.Apply(p1), s.Apply(p2), w);
    ASSERT_LT((moved - s.Apply(joint)).norm(), 1e-7) << "trial " << trial;
  }
  // On the segment, Eq. 2 proper: v = 0 and w the blend.
  const JointWeights on = SolveJointWeights({10, 0}, {0, 0}, {3, 0});
  EXPECT_NEAR(on.w, 0.3, 1e-12);
  EXPECT_NEAR(on.v, 0.0, 1e-12);
}

TEST(ContourKeypoints, SimilarityFitRecoversAKnownMotion) {
  cv::Mat a = Background(200, 160), b = Background(200, 160);
  DrawLimb(&a, {50, 60}, {140, 100}, 14);
  Similarity truth;
  truth.center = {95, 80};
  truth.a = std::cos(0.12) * 1.05;
  truth.b = std::sin(0.12) * 1.05;
  truth.t = {9, -6};
  DrawLimb(&b, truth.Apply({50, 60}), truth.Apply({140, 100}), 14 * 1.05);
  const FrameFeatures fa = ComputeFeatures(a), fb = ComputeFeatures(b);
  const Eigen::MatrixXd pts = RegionAround(ForegroundMask(a, EstimateBackground(a)),
                                           (Eigen::MatrixXd(2, 2) << 50, 60, 140, 100).finished(), 16, 2);
  ASSERT_GT(pts.rows(), 100);
  const RegionTemplate region = MakeTemplate(fa, pts);
  const Similarity fit = FitSimilarity(region, fb, Similarity{});
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(50, 60), Eigen::Vector2d(140, 100)}) {
    EXPECT_LT((fit.Apply(p) - truth.Apply(p)).norm(), 1.0);
  }
}

TEST(ContourLimb, ProposalFindsTheDrawnOutlinesOnBothSides) {
  const SplineBasis basis = MakeCatmullRomBasis(5, 16);
  for (const auto& [a, b] : std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>{
           {{40, 50}, {150, 50}}, {{60, 30}, {130, 140}}, {{150, 120}, {50, 40}}}) {
    cv::Mat img = Background(200, 170);
    const double hw = 12;
    DrawLimb(&img, a, b, hw);
    const cv::Mat mask = ForegroundMask(img, EstimateBackground(img));
    auto c = ProposeLimbCurves(img, mask, a, b, basis);
    ASSERT_TRUE(c.ok()) << c.status();
    const Eigen::Vector2d d = (b - a).normalized(), n(-d.y(), d.x());
    for (int k = 0; k < 2; ++k) {
      const Eigen::MatrixXd X = basis.B * c->control[k];
      for (int s = 0; s < X.rows(); ++s) {
        const double v = (X.row(s).transpose() - a).dot(n);
        // The walk stops at the outline's inner side (hw - 2) or inside it.
        EXPECT_NEAR(kCurveSide[k] * v, hw - 2, kProposalTolerance) << "curve " << k << " sample " << s;
      }
      const Eigen::Vector2d first = X.row(0).transpose(), last = X.row(X.rows() - 1).transpose();
      EXPECT_LT((first - a).norm(), (first - b).norm()) << "curve " << k << " runs proximal to distal";
      EXPECT_GT((last - a).norm(), (last - b).norm());
    }
  }
  cv::Mat img = Background(50, 50);
  auto bad = ProposeLimbCurves(img, ForegroundMask(img, EstimateBackground(img)), {10, 10}, {10.5, 10},
                               basis);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), testing::HasSubstr("shorter than 2 px"));
}

// A figure of eight limbs (two per arm / leg chain) plus a torso block
// translating and swinging one forearm: the tracker, given keyframes 0 and
// T, recovers the in-between joints.
// A figure (torso box, head disc, the eight limbs drawn by DrawLimb) moving
// along a curve over frames 0..T, the right forearm swinging about the
// elbow; with `occluder`, a box of the torso's colour covers the right
// forearm (all but its first few pixels) on frames [T/4, 3T/4].
void SyntheticFigure(int T, bool occluder, Clip* out, std::vector<Eigen::MatrixXd>* out_truth) {
  Clip& clip = *out;
  std::vector<Eigen::MatrixXd>& truth = *out_truth;
  for (int f = 0; f <= T; ++f) {
    const double t = static_cast<double>(f) / T;
    const Eigen::Vector2d shift(20 * std::sin(M_PI * t) + 10 * t, 6 * std::sin(2 * M_PI * t));
    Eigen::MatrixXd p(kNumJoints, 2);
    auto set = [&](Joint j, double x, double y) {
      p.row(Index(j)) = (Eigen::Vector2d(x, y) + shift).transpose();
    };
    set(Joint::kPelvis, 120, 150);
    set(Joint::kSpine, 120, 125);
    set(Joint::kThorax, 120, 100);
    set(Joint::kNeck, 120, 85);
    set(Joint::kHead, 120, 65);
    set(Joint::kLShoulder, 105, 95);
    set(Joint::kRShoulder, 135, 95);
    set(Joint::kLElbow, 80, 120);
    set(Joint::kRElbow, 160, 120);
    set(Joint::kLWrist, 70, 150);
    const double swing = 0.6 * std::sin(M_PI * t);
    set(Joint::kRWrist, 160 + 30 * std::sin(swing), 120 + 30 * std::cos(swing));
    set(Joint::kLHip, 110, 160);
    set(Joint::kRHip, 130, 160);
    set(Joint::kLKnee, 100, 200);
    set(Joint::kRKnee, 140, 200);
    set(Joint::kLAnkle, 95, 240);
    set(Joint::kRAnkle, 145, 240);
    cv::Mat img = Background(260, 270);
    cv::rectangle(img, cv::Point(int(p(Index(Joint::kThorax), 0)) - 14, int(p(Index(Joint::kNeck), 1))),
                  cv::Point(int(p(Index(Joint::kThorax), 0)) + 14, int(p(Index(Joint::kPelvis), 1)) + 8),
                  cv::Scalar(90, 40, 160), cv::FILLED);
    cv::circle(img, cv::Point(int(p(Index(Joint::kHead), 0)), int(p(Index(Joint::kHead), 1))), 14,
               cv::Scalar(120, 170, 230), cv::FILLED);
    for (const LimbBone& bone : LimbBones()) {
      DrawLimb(&img, p.row(bone.proximal).transpose(), p.row(bone.distal).transpose(), 7);
    }
    if (occluder && 4 * f >= T && 4 * f <= 3 * T) {
      const Eigen::Vector2d e = p.row(Index(Joint::kRElbow)).transpose();
      cv::rectangle(img, cv::Point(int(e.x()) - 22, int(e.y()) + 8), cv::Point(int(e.x()) + 40, int(e.y()) + 48),
                    cv::Scalar(90, 40, 160), cv::FILLED);
    }
    clip.frames.push_back(img);
    truth.push_back(p);
  }
}

TEST(ContourTracker, TracksASyntheticFigureBetweenKeyframes) {
  const int T = 8;
  Clip clip;
  std::vector<Eigen::MatrixXd> truth;
  SyntheticFigure(T, false, &clip, &truth);
  Annotations a;
  for (int f : {0, T}) {
    Keyframe k;
    k.frame = f;
    k.points = truth[f];
    a.keyframes.push_back(k);
  }
  auto tracker = MakeContourTracker();
  auto result = tracker->Track(clip, a);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->sequence.num_frames(), T + 1);
  EXPECT_TRUE(ValidateSequence(result->sequence).ok());
  double err = 0, interp = 0;
  int n = 0;
  for (int f = 1; f < T; ++f) {
    const double t = static_cast<double>(f) / T;
    for (int j = 0; j < kNumJoints; ++j, ++n) {
      err += (result->sequence.at(f, j) - truth[f].row(j).transpose()).norm();
      interp += ((1 - t) * truth[0].row(j) + t * truth[T].row(j) - truth[f].row(j)).norm();
    }
  }
  err /= n;
  interp /= n;
  EXPECT_LT(err, 1.5) << "interpolation would be off by " << interp;
  EXPECT_GT(interp, 5.0);
  EXPECT_EQ(result->curves.size(), static_cast<size_t>(T + 1));
  EXPECT_EQ(result->curves[3].size(), 2u * kNumLimbs);
  // A keyframe outside the clip is rejected with the field named.
  a.keyframes.back().frame = T + 5;
  auto bad = tracker->Track(clip, a);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
}

// Keyframes of the synthetic figure at `frames` with its true key points;
// with `outlines`, every limb's two outlines as a user would draw them
// (polylines at the drawn outline's centre, 6 px either side of the bone,
// running 20% beyond both joints) and the four calibration points of
// Fig. 3 where the joints' cross-sections meet them.
Annotations FigureKeyframes(const std::vector<Eigen::MatrixXd>& truth, const std::vector<int>& frames,
                            bool outlines) {
  Annotations a;
  for (int f : frames) {
    Keyframe k;
    k.frame = f;
    k.points = truth[f];
    if (outlines) {
      for (const LimbBone& bone : LimbBones()) {
        const Eigen::Vector2d p = truth[f].row(bone.proximal).transpose();
        const Eigen::Vector2d d = truth[f].row(bone.distal).transpose();
        const Eigen::Vector2d u = (d - p).normalized(), n(-u.y(), u.x());
        LimbAnnotation limb;
        Eigen::Matrix<double, 4, 2> cal;
        for (int c = 0; c < 2; ++c) {
          const double side = c == 0 ? 6.0 : -6.0;
          limb.outline[c].resize(7, 2);
          for (int i = 0; i < 7; ++i) {
            const double t = -0.2 + 1.4 * i / 6.0;
            limb.outline[c].row(i) = (p + t * (d - p) + side * n).transpose();
          }
          cal.row(2 * c) = (p + side * n).transpose();
          cal.row(2 * c + 1) = (d + side * n).transpose();
        }
        limb.calibration = cal;
        k.limbs[bone.name] = limb;
      }
    }
    a.keyframes.push_back(k);
  }
  return a;
}

double MeanJointError(const TrackResult& r, const std::vector<Eigen::MatrixXd>& truth, int lo, int hi) {
  double err = 0;
  int n = 0;
  for (int f = lo; f <= hi; ++f) {
    for (int j = 0; j < kNumJoints; ++j, ++n) err += (r.sequence.at(f, j) - truth[f].row(j).transpose()).norm();
  }
  return err / n;
}

TEST(ContourTracker, UsesTheUsersOutlinesAndCalibrationPoints) {
  const int T = 8;
  Clip clip;
  std::vector<Eigen::MatrixXd> truth;
  SyntheticFigure(T, false, &clip, &truth);
  const Annotations a = FigureKeyframes(truth, {0, T}, true);
  ASSERT_TRUE(ValidateAnnotations(a, T + 1).ok());
  auto result = MakeContourTracker()->Track(clip, a);
  ASSERT_TRUE(result.ok()) << result.status();
  // At a keyframe the curves are the user's (fitted by the spline): every
  // sample within a pixel of the drawn polyline's line.
  for (int l = 0; l < kNumLimbs; ++l) {
    const LimbAnnotation& user = a.keyframes[0].limbs.at(LimbBones()[l].name);
    for (int c = 0; c < 2; ++c) {
      const Eigen::MatrixXd& curve = result->curves[0][2 * l + c];
      ASSERT_GT(curve.rows(), 0) << LimbBones()[l].name;
      const Eigen::Vector2d a0 = user.outline[c].row(0).transpose(), a1 = user.outline[c].bottomRows(1).transpose();
      const Eigen::Vector2d dir = (a1 - a0).normalized();
      for (int i = 0; i < curve.rows(); ++i) {
        const Eigen::Vector2d q = curve.row(i).transpose() - a0;
        EXPECT_LT(std::abs(q.x() * dir.y() - q.y() * dir.x()), 1.0) << LimbBones()[l].name << " curve " << c;
      }
      // ... and as long: from 20% before the proximal joint to 20% past
      // the distal one (a proposal from the frame stays within the bone).
      EXPECT_LT((curve.row(0).transpose() - a0).norm(), 1.0) << LimbBones()[l].name << " curve " << c;
      EXPECT_LT((curve.bottomRows(1).transpose() - a1).norm(), 1.0) << LimbBones()[l].name << " curve " << c;
    }
  }
  // Key points at the keyframes as annotated; in between as good as from
  // key points alone (the calibration weights reproduce the joints).
  EXPECT_LT(MeanJointError(*result, truth, 0, 0), 1e-9);
  EXPECT_LT(MeanJointError(*result, truth, 1, T - 1), 1.5);
}

TEST(ContourTracker, FramesBeforeTheFirstAndAfterTheLastKeyframeFollowOneSide) {
  const int T = 12;
  Clip clip;
  std::vector<Eigen::MatrixXd> truth;
  SyntheticFigure(T, false, &clip, &truth);
  auto result = MakeContourTracker()->Track(clip, FigureKeyframes(truth, {3, 9}, false));
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->sequence.num_frames(), T + 1);
  EXPECT_TRUE(ValidateSequence(result->sequence).ok());
  // Held points (the keyframes' own, as an interpolating baseline would
  // hold them) are far off there; propagation from one side is not.
  double held = 0;
  int n = 0;
  for (int f : {0, 1, 2, 10, 11, 12}) {
    const Eigen::MatrixXd& key = truth[f < 3 ? 3 : 9];
    for (int j = 0; j < kNumJoints; ++j, ++n) held += (key.row(j) - truth[f].row(j)).norm();
  }
  held /= n;
  EXPECT_GT(held, 4.0);
  EXPECT_LT(MeanJointError(*result, truth, 0, 2), 0.5 * held);
  EXPECT_LT(MeanJointError(*result, truth, 10, T), 0.5 * held);
  EXPECT_LT(MeanJointError(*result, truth, 4, 8), 1.5);
}

// A random skeleton: each bone of KinematicBones() from its (already
// placed) proximal joint at a random angle and length.
Eigen::MatrixXd RandomSkeleton(std::mt19937* rng) {
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), length(15, 60), pos(100, 300);
  Eigen::MatrixXd p = Eigen::MatrixXd::Constant(kNumJoints, 2, std::nan(""));
  for (int j = 0; j < kNumJoints; ++j) p.row(j) << pos(*rng), pos(*rng);
  for (const KinematicBone& bone : KinematicBones()) {
    const double a = angle(*rng);
    p.row(bone.distal) = p.row(bone.proximal) + length(*rng) * Eigen::RowVector2d(std::cos(a), std::sin(a));
  }
  return p;
}

TEST(ContourKeypoints, BoneLengthPriorPutsUnsurePointsAtTheInterpolatedLength) {
  constexpr double kTolerance = 1e-9;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> noise(-25, 25), unit(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const int T = 2 + trial % 9;
    const Eigen::MatrixXd ka = RandomSkeleton(&rng), kb = RandomSkeleton(&rng);
    std::vector<Eigen::MatrixXd> tracked(T + 1);
    std::vector<Eigen::VectorXd> confidence(T + 1);
    for (int f = 0; f <= T; ++f) {
      tracked[f] = ka;
      for (int j = 0; j < kNumJoints; ++j) tracked[f].row(j) << ka(j, 0) + noise(rng), ka(j, 1) + noise(rng);
      confidence[f] = Eigen::VectorXd::NullaryExpr(kNumJoints, [&] { return unit(rng); });
    }
    tracked[0] = ka;
    tracked[T] = kb;
    std::vector<Eigen::MatrixXd> out = tracked;
    ApplyKinematicPrior(ka, kb, confidence, &out);
    EXPECT_TRUE(out[0].isApprox(ka) && out[T].isApprox(kb)) << "keyframes are kept";
    for (int f = 1; f < T; ++f) {
      const double tau = static_cast<double>(f) / T;
      for (const KinematicBone& bone : KinematicBones()) {
        const double la = (ka.row(bone.distal) - ka.row(bone.proximal)).norm();
        const double lb = (kb.row(bone.distal) - kb.row(bone.proximal)).norm();
        const Eigen::Vector2d root = out[f].row(bone.proximal).transpose();
        const Eigen::Vector2d before = tracked[f].row(bone.distal).transpose() - root;
        const Eigen::Vector2d after = out[f].row(bone.distal).transpose() - root;
        const double c = confidence[f](bone.distal);
        const double expected = (1 - c) * ((1 - tau) * la + tau * lb) + c * before.norm();
        ASSERT_NEAR(after.norm(), expected, kTolerance) << "trial " << trial << " frame " << f;
        ASSERT_NEAR(after.normalized().dot(before.normalized()), 1.0, kTolerance) << "direction kept";
      }
    }
  }
}

TEST(ContourKeypoints, BoneLengthPriorKeepsConfidentAndMissingPoints) {
  std::mt19937 rng(3);
  const Eigen::MatrixXd ka = RandomSkeleton(&rng), kb = RandomSkeleton(&rng);
  std::vector<Eigen::MatrixXd> points = {ka, RandomSkeleton(&rng), RandomSkeleton(&rng), kb};
  points[1].row(Index(Joint::kLWrist)).setConstant(std::nan(""));
  std::vector<Eigen::VectorXd> confidence(4, Eigen::VectorXd::Ones(kNumJoints));
  confidence[1].setZero();
  Eigen::MatrixXd kb_missing = kb;
  kb_missing.row(Index(Joint::kRAnkle)).setConstant(std::nan(""));  // the r_shin bone unknown
  std::vector<Eigen::MatrixXd> out = points;
  ApplyKinematicPrior(ka, kb_missing, confidence, &out);
  EXPECT_TRUE(out[2].isApprox(points[2])) << "confidence 1 keeps the tracked points";
  EXPECT_TRUE(out[1].row(Index(Joint::kLWrist)).array().isNaN().all()) << "missing stays missing";
  EXPECT_EQ(out[1].row(Index(Joint::kRAnkle)), points[1].row(Index(Joint::kRAnkle)))
      << "a bone missing in a keyframe is left alone";
  EXPECT_NE(out[1].row(Index(Joint::kLElbow)), points[1].row(Index(Joint::kLElbow)));
}

TEST(ContourKeypoints, BoneLengthPriorSendsJointsThatLeftTheFrameWhereTheirAnglesPutThem) {
  constexpr double kTolerance = 1e-9;
  // A figure at the top of a 200 x 200 frame with its right arm raised out
  // of it: upper arm straight up at both keyframes (elbow at y = -10),
  // forearm turning from up-left to up-right against it; in between the
  // tracker lost the arm (left it inside the frame, with low confidence).
  Eigen::MatrixXd ka = Eigen::MatrixXd::Constant(kNumJoints, 2, std::nan(""));
  auto set = [](Eigen::MatrixXd* p, Joint j, double x, double y) { p->row(Index(j)) << x, y; };
  set(&ka, Joint::kPelvis, 100, 80);
  set(&ka, Joint::kNeck, 100, 30);
  set(&ka, Joint::kRShoulder, 110, 30);
  set(&ka, Joint::kRElbow, 110, -10);
  set(&ka, Joint::kRWrist, 110 - 14.142, -10 - 14.142);
  Eigen::MatrixXd kb = ka;
  set(&kb, Joint::kRWrist, 110 + 14.142, -10 - 14.142);
  const int T = 4;
  std::vector<Eigen::MatrixXd> points(T + 1, ka);
  points[T] = kb;
  for (int f = 1; f < T; ++f) {
    set(&points[f], Joint::kRElbow, 112, 40);  // left behind, inside the frame
    set(&points[f], Joint::kRWrist, 114, 55);
  }
  const std::vector<Eigen::VectorXd> confidence(T + 1, Eigen::VectorXd::Constant(kNumJoints, 0.05));
  std::vector<Eigen::MatrixXd> out = points;
  ApplyKinematicPrior(ka, kb, confidence, &out, Eigen::Vector2d(200, 200));
  for (int f = 1; f < T; ++f) {
    const double tau = static_cast<double>(f) / T;
    const Eigen::Vector2d elbow = out[f].row(Index(Joint::kRElbow)).transpose();
    EXPECT_NEAR((elbow - Eigen::Vector2d(110, -10)).norm(), 0.0, kTolerance) << "frame " << f;
    // The forearm turns from -135 to -45 degrees (image angles) at 20 px.
    const double a = (-135 + 90 * tau) * M_PI / 180;
    const Eigen::Vector2d wrist = elbow + 20 * Eigen::Vector2d(std::cos(a), std::sin(a));
    EXPECT_LT((out[f].row(Index(Joint::kRWrist)).transpose() - wrist).norm(), 1e-3) << "frame " << f;
  }
  // Without the frame's size only the length prior acts: the direction of
  // the tracked point is kept.
  std::vector<Eigen::MatrixXd> plain = points;
  ApplyKinematicPrior(ka, kb, confidence, &plain);
  const Eigen::Vector2d shoulder(110, 30);
  const Eigen::Vector2d before = points[2].row(Index(Joint::kRElbow)).transpose() - shoulder;
  const Eigen::Vector2d after = plain[2].row(Index(Joint::kRElbow)).transpose() - shoulder;
  EXPECT_NEAR(after.normalized().dot(before.normalized()), 1.0, kTolerance);
}

TEST(ContourTracker, ForearmHiddenByABoxStaysAtItsBoneLength) {
  const int T = 12;
  Clip clip;
  std::vector<Eigen::MatrixXd> truth;
  SyntheticFigure(T, true, &clip, &truth);
  Annotations a;
  for (int f : {0, T}) {
    Keyframe k;
    k.frame = f;
    k.points = truth[f];
    a.keyframes.push_back(k);
  }
  const int elbow = Index(Joint::kRElbow), wrist = Index(Joint::kRWrist);
  struct Run {
    double length_error = 0;  // mean | |wrist - elbow| - 30 | on the occluded frames
  };
  auto run = [&](bool prior) {
    ContourOptions o;
    o.kinematic_prior = prior;
    auto result = MakeContourTracker(o)->Track(clip, a);
    EXPECT_TRUE(result.ok()) << result.status();
    EXPECT_TRUE(ValidateSequence(result->sequence).ok());
    Run r;
    int n = 0;
    for (int f = 1; f < T; ++f) {
      if (4 * f < T || 4 * f > 3 * T) continue;  // the occluded frames
      const Eigen::Vector2d e = result->sequence.at(f, elbow), w = result->sequence.at(f, wrist);
      r.length_error += std::abs((w - e).norm() - 30.0);  // the forearm is 30 px
      ++n;
    }
    r.length_error /= n;
    return r;
  };
  // The hidden forearm's tracked direction is poor either way (the wrist
  // tens of px off: nothing in the box says where it went); the prior keeps
  // its length, which without it drifts by about half the bone.
  constexpr double kLengthTolerance = 0.25 * 30.0;  // px: a quarter of the bone
  const Run with = run(true), without = run(false);
  EXPECT_LT(with.length_error, kLengthTolerance)
      << "without the prior " << without.length_error << " px";
  EXPECT_LT(with.length_error, 0.5 * without.length_error);
}

TEST(ContourTracker, HeadLeavingTheFrameAtAKeyframeMovesWithTheTorso) {
  const int T = 8;
  Clip clip;
  std::vector<Eigen::MatrixXd> truth;
  SyntheticFigure(T, false, &clip, &truth);
  // The figure rises until its head (a disc of radius 14 at y = 65 + shift)
  // and neck are wholly above the top edge at the last keyframe: the head's
  // region there has no pixels.
  for (int f = 0; f <= T; ++f) {
    const double dy = -110.0 * f / T;
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 0, 0, 1, dy);
    cv::Mat moved;
    cv::warpAffine(clip.frames[f], moved, m, clip.frames[f].size(), cv::INTER_NEAREST,
                   cv::BORDER_CONSTANT, cv::Scalar(215, 225, 205));
    clip.frames[f] = moved;
    truth[f].col(1).array() += dy;
  }
  const int head = Index(Joint::kHead);
  ASSERT_LT(truth[T](Index(Joint::kNeck), 1) + 12, 0) << "head and neck outside the last frame";
  Annotations a;
  for (int f : {0, T}) {
    Keyframe k;
    k.frame = f;
    k.points = truth[f];
    a.keyframes.push_back(k);
  }
  auto head_error = [&](bool fallback, bool prior) {
    ContourOptions o;
    o.rigid_fallback = fallback;
    // The bone-length prior sends a head that left the frame where its
    // angle puts it, which hides what the fallback does: off for that.
    o.kinematic_prior = prior;
    auto result = MakeContourTracker(o)->Track(clip, a);
    EXPECT_TRUE(result.ok()) << result.status();
    double e = 0;
    for (int f = 1; f < T; ++f) e += (result->sequence.at(f, head) - truth[f].row(head).transpose()).norm();
    return e / (T - 1);
  };
  constexpr double kHeadTolerance = 5.0;  // px, about a third of the head's radius
  const double with = head_error(true, false), without = head_error(false, false);
  EXPECT_LT(with, kHeadTolerance) << "without the fallback " << without << " px";
  EXPECT_LT(with, 0.6 * without);
  EXPECT_LT(head_error(true, true), kHeadTolerance) << "the defaults";
}

TEST(ContourLimb, UserOutlinesAreOrientedProximalToDistalCurveZeroOnPlusN) {
  const SplineBasis basis = MakeCatmullRomBasis(5, 16);
  const Eigen::Vector2d a(10, 10), b(110, 10);  // n = (0, 1): +n is down
  LimbAnnotation limb;
  // Given upper (-n) first and running distal to proximal.
  limb.outline[0] = (Eigen::MatrixXd(3, 2) << 100, 2, 60, 2, 20, 2).finished();
  limb.outline[1] = (Eigen::MatrixXd(2, 2) << 20, 18, 100, 18).finished();
  const LimbCurves c = CurvesFromOutline(limb, a, b, basis);
  const Eigen::MatrixXd x0 = basis.B * c.control[0], x1 = basis.B * c.control[1];
  EXPECT_NEAR(x0(0, 1), 18, 1e-6);  // curve 0 is the lower one (+n)
  EXPECT_NEAR(x1(0, 1), 2, 1e-6);
  EXPECT_NEAR(x0(0, 0), 20, 1e-6);  // both start at the proximal end
  EXPECT_NEAR(x1(0, 0), 20, 1e-6);
  EXPECT_NEAR(x1(15, 0), 100, 1e-6);
}

TEST(ContourTracker, RejectsBadOptionsAndHonoursCancellation) {
  ContourOptions bad;
  bad.control_points = 2;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_THAT(why, testing::HasSubstr("control_points"));
  for (auto breaks : std::vector<std::function<void(BoneSearchOptions*)>>{
           [](BoneSearchOptions* b) { b->bins = 4; }, [](BoneSearchOptions* b) { b->truncation = 0; },
           [](BoneSearchOptions* b) { b->max_step = std::nan(""); },
           [](BoneSearchOptions* b) { b->smoothness = -1; }}) {
    ContourOptions o;
    breaks(&o.bone);
    why.clear();
    EXPECT_FALSE(o.IsValid(&why));
    EXPECT_THAT(why, testing::HasSubstr("bone."));
  }
  Clip clip;
  for (int f = 0; f < 5; ++f) {
    cv::Mat img = Background(120, 120);
    DrawLimb(&img, {30.0 + f, 40}, {90.0 + f, 60}, 8);
    clip.frames.push_back(img);
  }
  Annotations a;
  for (int f : {0, 4}) {
    Keyframe k;
    k.frame = f;
    k.points = Eigen::MatrixXd::Constant(kNumJoints, 2, std::nan(""));
    k.points.row(Index(Joint::kRElbow)) << 30.0 + f, 40;
    k.points.row(Index(Joint::kRWrist)) << 90.0 + f, 60;
    a.keyframes.push_back(k);
  }
  auto invalid = MakeContourTracker(bad)->Track(clip, a);
  EXPECT_EQ(invalid.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(invalid.status().message()), testing::HasSubstr("control_points"));
  int calls = 0;
  auto cancelled = MakeContourTracker()->Track(clip, a, [&](int, int, std::string_view) {
    ++calls;
    return false;
  });
  EXPECT_EQ(cancelled.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(calls, 1);
  // Only the forearm annotated: it is tracked, points annotated nowhere
  // stay missing (confidence 0), and the result is a valid sequence.
  auto ok = MakeContourTracker()->Track(clip, a);
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_TRUE(ValidateSequence(ok->sequence).ok());
  EXPECT_LT((ok->sequence.at(2, Index(Joint::kRWrist)) - Eigen::Vector2d(92, 60)).norm(), 1.0);
  EXPECT_TRUE(std::isnan(ok->sequence.at(2, Index(Joint::kHead)).x()));
  EXPECT_EQ(ok->sequence.confidence(2, Index(Joint::kHead)), 0.0);
  EXPECT_EQ(ok->curves[2][2 * 3].rows(), 16);  // r_forearm is limb 3
  EXPECT_EQ(ok->curves[2][0].rows(), 0);       // l_upper_arm was not tracked
}

}  // namespace
}  // namespace toonstyle::tracking
