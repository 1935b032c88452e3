// Tests of the bone-length constraints (core/skeleton/bones.h): bone vectors
// and their inverse, the standing height, and the projection ClampBoneLengths
// (identity within the limits, exact limit along the bone's own direction,
// subtrees carried rigidly, idempotent) over thousands of seeded postures.
#include "core/skeleton/bones.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/unit/skeleton/test_util.h"

namespace toonstyle {
namespace {

// Positions are a few hundred units from the origin; sums of 16 bones of
// such size round at this relative level.
constexpr double kRoundingRelTol = 1e-12;
// A clamped bone may come out a few ulps longer than its limit.
constexpr double kLengthRelTol = 1e-12;

// True when joint j lies in the subtree of joint root (root included).
bool InSubtree(int j, int root) {
  for (; j >= 0; j = kJointParents[j]) {
    if (j == root) return true;
  }
  return false;
}

// One posture of `body` posed along the tree from a root in [-500, 500]^2:
// bone j points in a random direction with length bone_length[j] times a
// factor in [lo, hi] (hi > 1 stretches bones beyond their limit).
Eigen::RowVectorXd RandomPosture(std::mt19937* rng, const BodyProportion& body,
                                 double lo, double hi) {
  std::uniform_real_distribution<double> angle(0, 2 * std::numbers::pi),
      factor(lo, hi), root(-500, 500);
  Eigen::RowVectorXd p(kFeatureDim);
  p(0) = root(*rng);
  p(1) = root(*rng);
  for (int j = 1; j < kNumJoints; ++j) {
    const int q = kJointParents[j];
    const double a = angle(*rng), l = body.bone_length[j] * factor(*rng);
    p(2 * j) = p(2 * q) + l * std::cos(a);
    p(2 * j + 1) = p(2 * q + 1) + l * std::sin(a);
  }
  return p;
}

Eigen::MatrixXd RandomPostures(std::mt19937* rng, const BodyProportion& body,
                               int frames, double lo, double hi) {
  Eigen::MatrixXd out(frames, kFeatureDim);
  for (int f = 0; f < frames; ++f) out.row(f) = RandomPosture(rng, body, lo, hi);
  return out;
}

Eigen::Vector2d Bone(const Eigen::MatrixXd& p, Eigen::Index f, int j) {
  const int q = kJointParents[j];
  return {p(f, 2 * j) - p(f, 2 * q), p(f, 2 * j + 1) - p(f, 2 * q + 1)};
}

Eigen::Vector2d Point(const Eigen::MatrixXd& p, Eigen::Index f, int j) {
  return {p(f, 2 * j), p(f, 2 * j + 1)};
}

double ShortestBone(const BodyProportion& body) {
  double out = std::numeric_limits<double>::infinity();
  for (int j = 1; j < kNumJoints; ++j) out = std::min(out, body.bone_length[j]);
  return out;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

TEST(BoneVectors, RoundTripAndColumnsAreChildMinusParent) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const BodyProportion body = testing::RandomProportion(&rng, 40.0);
    const Eigen::MatrixXd p = RandomPostures(&rng, body, 5, 0.2, 2.0);
    const Eigen::MatrixXd e = BoneVectors(p);
    ASSERT_EQ(e.rows(), p.rows());
    ASSERT_EQ(e.cols(), kFeatureDim);
    for (Eigen::Index f = 0; f < p.rows(); ++f) {
      EXPECT_EQ(e(f, 0), p(f, 0));
      EXPECT_EQ(e(f, 1), p(f, 1));
      for (int j = 1; j < kNumJoints; ++j) {
        EXPECT_EQ(e(f, 2 * j), Bone(p, f, j).x()) << "joint " << j;
        EXPECT_EQ(e(f, 2 * j + 1), Bone(p, f, j).y()) << "joint " << j;
      }
    }
    const double scale = p.cwiseAbs().maxCoeff();
    EXPECT_LE((PosturesFromBones(e) - p).cwiseAbs().maxCoeff(), kRoundingRelTol * scale)
        << "trial " << trial;
    EXPECT_LE((BoneVectors(PosturesFromBones(e)) - e).cwiseAbs().maxCoeff(),
              kRoundingRelTol * scale)
        << "trial " << trial;
  }
}

TEST(BoneLengths, RootColumnZeroOthersTheBoneNorms) {
  std::mt19937 rng(2);
  const BodyProportion body = testing::RandomProportion(&rng, 10.0);
  const Eigen::MatrixXd p = RandomPostures(&rng, body, 20, 0.3, 1.7);
  const Eigen::MatrixXd len = BoneLengths(p);
  ASSERT_EQ(len.rows(), 20);
  ASSERT_EQ(len.cols(), kNumJoints);
  for (Eigen::Index f = 0; f < p.rows(); ++f) {
    EXPECT_EQ(len(f, 0), 0.0);
    for (int j = 1; j < kNumJoints; ++j) {
      EXPECT_NEAR(len(f, j), Bone(p, f, j).norm(), kRoundingRelTol * len(f, j));
    }
  }
}

TEST(StandingHeight, TemplateIsOneAndScalesWithTheBody) {
  EXPECT_NEAR(StandingHeight(TemplateProportion()), 1.0, 1e-12);
  BodyProportion doubled = TemplateProportion();
  for (double& b : doubled.bone_length) b *= 2;
  EXPECT_NEAR(StandingHeight(doubled), 2.0, 1e-12);
  // Legs count once (the mean of left and right); arms and hips not at all.
  BodyProportion p = TemplateProportion();
  p.bone_length[Index(Joint::kRKnee)] += 0.2;
  p.bone_length[Index(Joint::kLKnee)] -= 0.2;
  p.bone_length[Index(Joint::kRAnkle)] += 0.1;
  p.bone_length[Index(Joint::kRElbow)] *= 3;
  p.bone_length[Index(Joint::kLHip)] *= 3;
  EXPECT_NEAR(StandingHeight(p), 1.05, 1e-12);
}

TEST(MaxBoneStretch, LargestRatioOverTheBonesOfEachFrame) {
  std::mt19937 rng(3);
  const BodyProportion body = testing::RandomProportion(&rng, 30.0);
  Eigen::MatrixXd p = RandomPostures(&rng, body, 16, 0.5, 0.9);
  // Frame f has bone f + 1 at 1.3 times its reference (its subtree moved
  // rigidly with it), the others at most 0.9.
  for (int f = 0; f < kNumBones; ++f) {
    const int j = f + 1;
    const Eigen::Vector2d e = Bone(p, f, j);
    const Eigen::Vector2d shift = (1.3 * body.bone_length[j] / e.norm() - 1) * e;
    for (int k = 0; k < kNumJoints; ++k) {
      if (InSubtree(k, j)) p.block<1, 2>(f, 2 * k) += shift.transpose();
    }
  }
  const Eigen::VectorXd s = MaxBoneStretch(p, body);
  ASSERT_EQ(s.size(), kNumBones);
  for (int f = 0; f < kNumBones; ++f) EXPECT_NEAR(s(f), 1.3, 1e-9) << "bone " << f + 1;
}

TEST(ClampBoneLengths, PostureWithinLimitsIsReturnedBitIdentical) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 100; ++trial) {
    const BodyProportion body = testing::RandomProportion(&rng, 50.0);
    // Scaled after posing, so that a child's coordinates are not its
    // parent's plus an exact bone vector (as a transfer's output is not).
    const Eigen::MatrixXd p = RandomPostures(&rng, body, 10, 0.2, 1.0) * 0.7;
    const Eigen::MatrixXd c = ClampBoneLengths(p, body);
    ASSERT_EQ(c.rows(), p.rows());
    ASSERT_EQ(c.cols(), kFeatureDim);
    EXPECT_TRUE((c.array() == p.array()).all())
        << "trial " << trial << ": largest change " << (c - p).cwiseAbs().maxCoeff();
  }
}

// Every bone in turn stretched to 1.5 times its limit (its subtree moved
// rigidly with it) in an otherwise valid posture.
TEST(ClampBoneLengths, StretchedBoneShortenedToItsLimitAlongItsDirectionSubtreeCarried) {
  std::mt19937 rng(5);
  const BodyProportion body = testing::RandomProportion(&rng, 25.0);
  for (int j = 1; j < kNumJoints; ++j) {
    SCOPED_TRACE(std::string("bone ") + std::string(kJointNames[j]));
    Eigen::MatrixXd p = RandomPostures(&rng, body, 1, 0.4, 0.95);
    const Eigen::Vector2d e = Bone(p, 0, j);
    const Eigen::Vector2d shift = (1.5 * body.bone_length[j] / e.norm() - 1) * e;
    for (int k = 0; k < kNumJoints; ++k) {
      if (InSubtree(k, j)) p.block<1, 2>(0, 2 * k) += shift.transpose();
    }
    const Eigen::MatrixXd c = ClampBoneLengths(p, body);
    const double scale = p.cwiseAbs().maxCoeff();
    // Exactly the limit, along the input bone's own direction.
    const Eigen::Vector2d in = Bone(p, 0, j), out = Bone(c, 0, j);
    EXPECT_NEAR(out.norm(), body.bone_length[j], kLengthRelTol * scale);
    EXPECT_GT(in.dot(out), 0);
    EXPECT_NEAR(Cross(in.normalized(), out.normalized()), 0, kRoundingRelTol * scale);
    // The subtree moved by one vector (rigidly), back by the stretch; every
    // other joint stayed where it was.
    const Eigen::Vector2d moved = Point(c, 0, j) - Point(p, 0, j);
    EXPECT_NEAR((moved + 0.5 * body.bone_length[j] * e.normalized()).norm(), 0,
                kRoundingRelTol * scale);
    for (int k = 0; k < kNumJoints; ++k) {
      const Eigen::Vector2d d = Point(c, 0, k) - Point(p, 0, k);
      if (InSubtree(k, j)) {
        EXPECT_NEAR((d - moved).norm(), 0, kRoundingRelTol * scale) << kJointNames[k];
        if (k != j) {
          EXPECT_NEAR((Bone(c, 0, k) - Bone(p, 0, k)).norm(), 0, kRoundingRelTol * scale)
              << "child bone " << kJointNames[k] << " changed";
        }
      } else {
        EXPECT_EQ(c(0, 2 * k), p(0, 2 * k)) << kJointNames[k] << " moved";
        EXPECT_EQ(c(0, 2 * k + 1), p(0, 2 * k + 1)) << kJointNames[k] << " moved";
      }
    }
  }
}

TEST(ClampBoneLengths, RandomPosturesWithinLimitsIdempotentUnstretchedBonesKept) {
  std::mt19937 rng(6);
  constexpr int kTrials = 4000;
  int clamped_bones = 0, kept_bones = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const BodyProportion body = testing::RandomProportion(&rng, trial % 2 ? 1.0 : 60.0);
    const Eigen::MatrixXd p = RandomPostures(&rng, body, 1, 0.2, 2.0);
    const Eigen::MatrixXd c = ClampBoneLengths(p, body);
    ASSERT_TRUE(c.allFinite()) << "trial " << trial;
    const double scale = p.cwiseAbs().maxCoeff();
    EXPECT_EQ(c(0, 0), p(0, 0));
    EXPECT_EQ(c(0, 1), p(0, 1));
    for (int j = 1; j < kNumJoints; ++j) {
      const Eigen::Vector2d in = Bone(p, 0, j), out = Bone(c, 0, j);
      const double limit = body.bone_length[j];
      ASSERT_LE(out.norm(), limit + kLengthRelTol * scale) << "trial " << trial << " bone " << j;
      if (in.norm() <= limit) {
        ++kept_bones;
        ASSERT_NEAR((out - in).norm(), 0, kRoundingRelTol * scale) << "trial " << trial << " bone " << j;
      } else {
        ++clamped_bones;
        ASSERT_NEAR(out.norm(), limit, kLengthRelTol * scale) << "trial " << trial << " bone " << j;
        ASSERT_NEAR(Cross(in.normalized(), out.normalized()), 0, kRoundingRelTol * scale);
        ASSERT_GT(in.dot(out), 0);
      }
    }
    const Eigen::MatrixXd cc = ClampBoneLengths(c, body);
    ASSERT_LE((cc - c).cwiseAbs().maxCoeff(), kRoundingRelTol * scale) << "trial " << trial;
    ASSERT_LE(MaxBoneStretch(c, body)(0), 1 + kLengthRelTol * scale / ShortestBone(body))
        << "trial " << trial;
  }
  // Both branches were exercised many times.
  EXPECT_GT(clamped_bones, kTrials);
  EXPECT_GT(kept_bones, kTrials);
}

TEST(ClampBoneLengths, NanPointMakesOnlyItsSubtreeNan) {
  std::mt19937 rng(7);
  const BodyProportion body = testing::RandomProportion(&rng, 20.0);
  Eigen::MatrixXd p = RandomPostures(&rng, body, 2, 0.3, 1.8);
  const int elbow = Index(Joint::kLElbow);
  p(1, 2 * elbow) = p(1, 2 * elbow + 1) = std::numeric_limits<double>::quiet_NaN();
  const Eigen::MatrixXd c = ClampBoneLengths(p, body);
  EXPECT_TRUE(c.row(0).allFinite());
  for (int k = 0; k < kNumJoints; ++k) {
    const bool nan = std::isnan(c(1, 2 * k)) && std::isnan(c(1, 2 * k + 1));
    EXPECT_EQ(nan, InSubtree(k, elbow)) << kJointNames[k];
  }
}

}  // namespace
}  // namespace toonstyle
