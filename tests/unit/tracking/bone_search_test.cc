// Articulated bone search (bone_search.h): a drawn limb swinging about a
// known pivot is followed through an interval from its two keyframes, also
// where it swings out and back (so the keyframes' angles alone, or any
// interpolation between them, would be wrong in the middle), while a box
// covers part of it, and when the ends are too far apart for max_step.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/tracking/bone_search.h"
#include "core/tracking/contour_image.h"

namespace toonstyle::tracking {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kAngleTolerance = 2.0 * kDeg;      // grid of 2 degrees, refined
constexpr double kOccludedTolerance = 4.0 * kDeg;   // a third of the limb covered
constexpr double kLength = 70.0, kHalfWidth = 9.0;
const Eigen::Vector2d kPivot(100, 100);

// A limb from the pivot at `angle`: colour varying along it, dark outline.
cv::Mat DrawFrame(double angle, bool box) {
  cv::Mat img(200, 200, CV_8UC3, cv::Scalar(230, 230, 230));
  const Eigen::Vector2d d(std::cos(angle), std::sin(angle)), n(-d.y(), d.x());
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const Eigen::Vector2d p = Eigen::Vector2d(x, y) - kPivot;
      const double u = p.dot(d), v = p.dot(n);
      if (u < 0 || u > kLength || std::abs(v) > kHalfWidth) continue;
      const double t = u / kLength;
      img.at<cv::Vec3b>(y, x) = std::abs(v) > kHalfWidth - 2
                                    ? cv::Vec3b(30, 30, 30)
                                    : cv::Vec3b(static_cast<uchar>(50 + 160 * t), 120,
                                                static_cast<uchar>(210 - 150 * t));
    }
  }
  if (box) {
    // Covers the limb's middle third wherever it points (a ring sector
    // would be exact; a filled circle around the pivot's mid-range is
    // simpler and covers more than a third of the samples).
    cv::circle(img, cv::Point(static_cast<int>(kPivot.x() + 0.5 * kLength * d.x()),
                              static_cast<int>(kPivot.y() + 0.5 * kLength * d.y())),
               static_cast<int>(kLength / 6), cv::Scalar(90, 160, 90), cv::FILLED);
  }
  return img;
}

// Samples across the limb at a keyframe (what the tracker gives: between
// and a little beyond its curves).
Eigen::MatrixXd SamplesAcross(double angle) {
  const Eigen::Vector2d d(std::cos(angle), std::sin(angle)), n(-d.y(), d.x());
  Eigen::MatrixXd pts(16 * 7, 2);
  int k = 0;
  for (int s = 0; s < 16; ++s) {
    for (int c = 0; c < 7; ++c) {
      const double u = kLength * (s + 0.5) / 16, v = (c - 3) * (kHalfWidth + 2) / 3.0;
      pts.row(k++) = (kPivot + u * d + v * n).transpose();
    }
  }
  return pts;
}

struct Interval {
  std::vector<FrameFeatures> features;
  std::vector<const FrameFeatures*> frames;
  std::vector<Eigen::Vector2d> prox;
  std::vector<double> length;
  BoneTemplate first, last;
};

Interval MakeInterval(const std::vector<double>& angles, bool box) {
  Interval iv;
  const int n = static_cast<int>(angles.size());
  for (int f = 0; f < n; ++f) iv.features.push_back(ComputeFeatures(DrawFrame(angles[f], box && f > 0 && f < n - 1)));
  for (const FrameFeatures& f : iv.features) iv.frames.push_back(&f);
  iv.prox.assign(n, kPivot);
  iv.length.assign(n, kLength);
  auto tip = [](double a) -> Eigen::Vector2d { return kPivot + kLength * Eigen::Vector2d(std::cos(a), std::sin(a)); };
  iv.first = MakeBoneTemplate(iv.features[0], SamplesAcross(angles[0]), kPivot, tip(angles[0]));
  iv.last = MakeBoneTemplate(iv.features[n - 1], SamplesAcross(angles[n - 1]), kPivot, tip(angles[n - 1]));
  return iv;
}

double AngleError(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }

TEST(BoneSearch, CostIsLowestAtTheDrawnAngle) {
  const Interval iv = MakeInterval({0.3, 0.3}, false);
  const double at = BoneCost(iv.first, iv.features[1], kPivot, kLength, 0.3, 0.15);
  EXPECT_LT(at, 0.02);
  for (double off : {-0.5, -0.2, 0.2, 0.5}) {
    EXPECT_GT(BoneCost(iv.first, iv.features[1], kPivot, kLength, 0.3 + off, 0.15), at + 0.1) << off;
  }
}

TEST(BoneSearch, FollowsASwingOutAndBackBetweenEqualKeyframes) {
  // 0 -> 80 degrees -> 0 over 17 frames: both keyframes say 0.
  std::vector<double> angles;
  for (int f = 0; f <= 16; ++f) angles.push_back(80 * kDeg * std::sin(M_PI * f / 16));
  const Interval iv = MakeInterval(angles, false);
  const BonePath path = SearchBonePath(iv.frames, iv.prox, iv.length, {&iv.first, &iv.last},
                                       angles.front(), angles.back());
  ASSERT_EQ(path.angle.size(), angles.size());
  for (size_t f = 0; f < angles.size(); ++f) {
    EXPECT_LT(AngleError(path.angle[f], angles[f]), kAngleTolerance) << "frame " << f;
  }
  EXPECT_EQ(path.cost.front(), 0.0);
  EXPECT_EQ(path.cost.back(), 0.0);
}

TEST(BoneSearch, FollowsAFastTurnWithPartOfTheLimbCovered) {
  // Random accelerating turn through -170 -> +150 degrees (across the
  // grid's wrap at +-180), the middle of the limb under a box.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> speed(10, 30);
  std::vector<double> angles = {-170 * kDeg};
  for (int f = 1; f <= 12; ++f) angles.push_back(std::remainder(angles.back() - speed(rng) * kDeg, 2 * M_PI));
  const Interval iv = MakeInterval(angles, true);
  const BonePath path = SearchBonePath(iv.frames, iv.prox, iv.length, {&iv.first, &iv.last},
                                       angles.front(), angles.back());
  for (size_t f = 0; f < angles.size(); ++f) {
    EXPECT_LT(AngleError(path.angle[f], angles[f]), kOccludedTolerance) << "frame " << f;
  }
}

TEST(BoneSearch, OneSidedIntervalEndsFree) {
  std::vector<double> angles;
  for (int f = 0; f <= 8; ++f) angles.push_back(0.5 + 12 * kDeg * f);
  const Interval iv = MakeInterval(angles, false);
  const BonePath path = SearchBonePath(iv.frames, iv.prox, iv.length, {&iv.first, nullptr},
                                       angles.front(), std::nan(""));
  for (size_t f = 0; f < angles.size(); ++f) {
    EXPECT_LT(AngleError(path.angle[f], angles[f]), kAngleTolerance) << "frame " << f;
  }
}

TEST(BoneSearch, EndsBeyondMaxStepTurnAtConstantSpeed) {
  // Two frames only, ends 120 degrees apart with max_step 46 degrees: no
  // path on the grid; the search turns the shorter way at constant speed.
  const Interval iv = MakeInterval({0.0, 0.0, 2.1}, false);
  const BonePath path = SearchBonePath(iv.frames, iv.prox, iv.length, {&iv.first, &iv.last}, 0.0, 2.1);
  ASSERT_EQ(path.angle.size(), 3u);
  EXPECT_NEAR(path.angle[1], 1.05, 1e-9);
  EXPECT_EQ(path.cost[1], 1.0);
}

}  // namespace
}  // namespace toonstyle::tracking
