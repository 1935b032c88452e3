// Eq. (4) unification: W_char properties, inverse round trips, proportions.
#include "core/skeleton/unify.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/unit/skeleton/test_util.h"

namespace toonstyle {
namespace {

using ::testing::HasSubstr;

// Round-trip error allowed relative to the coordinate magnitude (~1e3).
constexpr double kRoundTripTol = 1e-9;
constexpr double kMatrixTol = 1e-12;
constexpr int kTrials = 300;

double BoneLength(const SkeletonSequence& s, int f, int j) {
  return (s.at(f, j) - s.at(f, kJointParents[j])).norm();
}

TEST(Unify, TemplateHasStandingHeightOneAndHumanRatios) {
  const BodyProportion t = TemplateProportion();
  ASSERT_TRUE(ValidateProportion(t).ok());
  auto l = [&t](Joint j) { return t.bone_length[Index(j)]; };
  // Standing straight: chain ankle -> pelvis plus chain head -> pelvis.
  double height = 0;
  for (int j : {Index(Joint::kRAnkle), Index(Joint::kHead)}) {
    for (; j > 0; j = kJointParents[j]) {
      height += t.bone_length[j] * (j == Index(Joint::kRHip) ? 0 : 1);
    }
  }
  EXPECT_NEAR(height, 1.0, 1e-12);
  EXPECT_EQ(l(Joint::kLKnee), l(Joint::kRKnee));  // symmetric
  EXPECT_GT(l(Joint::kRKnee),
            l(Joint::kLElbow));  // thigh longer than upper arm
}

TEST(Unify, MatrixTimesInverseIsIdentity) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    auto u = Unifier::Create(testing::RandomProportion(&rng, 100));
    ASSERT_TRUE(u.ok());
    const Eigen::MatrixXd i =
        Eigen::MatrixXd::Identity(kFeatureDim, kFeatureDim);
    EXPECT_LT((u->Matrix() * u->InverseMatrix() - i).cwiseAbs().maxCoeff(),
              kMatrixTol);
    EXPECT_LT((u->InverseMatrix() * u->Matrix() - i).cwiseAbs().maxCoeff(),
              kMatrixTol);
  }
}

TEST(Unify, TreeWalkEqualsMatrixOnCompletePostures) {
  std::mt19937 rng(12);
  const BodyProportion body = testing::RandomProportion(&rng, 50);
  auto u = Unifier::Create(body);
  ASSERT_TRUE(u.ok());
  const SkeletonSequence s =
      testing::RandomPoses(&rng, body, 40, CoordinateSpace::kWorld);
  const Eigen::MatrixXd dense =
      (u->Matrix() * s.points.transpose()).transpose();
  EXPECT_LT((u->Apply(s.points) - dense).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::MatrixXd back =
      (u->InverseMatrix() * dense.transpose()).transpose();
  EXPECT_LT((u->ApplyInverse(dense) - back).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Unify, InverseRestoresInputOverRandomTrials) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < kTrials; ++trial) {
    const auto space =
        trial % 2 ? CoordinateSpace::kImage : CoordinateSpace::kWorld;
    const BodyProportion body = testing::RandomProportion(&rng, 1 + trial);
    auto u = Unifier::Create(body);
    ASSERT_TRUE(u.ok());
    SkeletonSequence s = testing::RandomPoses(&rng, body, 8, space);
    s.image_width = 640;
    auto unified = u->ToTemplate(s);
    ASSERT_TRUE(unified.ok()) << unified.status();
    EXPECT_EQ(unified->templ.space, CoordinateSpace::kTemplate);
    EXPECT_EQ(unified->templ.unit, "template");
    EXPECT_TRUE((unified->templ.points.leftCols<2>().array() == 0).all());
    auto back = u->FromTemplate(*unified);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->space, space);
    EXPECT_EQ(back->unit, s.unit);
    EXPECT_EQ(back->image_width, 640);
    const double scale = 1.0 + s.points.cwiseAbs().maxCoeff();
    EXPECT_LT((back->points - s.points).cwiseAbs().maxCoeff(),
              kRoundTripTol * scale)
        << "trial " << trial;
    EXPECT_EQ(back->confidence, s.confidence);
  }
}

TEST(Unify, BoneLengthsAtReferenceBecomeTemplateLengths) {
  std::mt19937 rng(14);
  const BodyProportion body = testing::RandomProportion(&rng, 80);
  auto u = Unifier::Create(body);
  ASSERT_TRUE(u.ok());
  // A frame whose bones all have the character's reference length.
  SkeletonSequence s =
      testing::RandomPoses(&rng, body, 1, CoordinateSpace::kImage);
  for (int j = 1; j < kNumJoints; ++j) {
    const Eigen::Vector2d dir =
        (s.at(0, j) - s.at(0, kJointParents[j])).normalized();
    s.set(0, j, s.at(0, kJointParents[j]) + body.bone_length[j] * dir);
  }
  auto t = u->ToTemplate(s);
  ASSERT_TRUE(t.ok());
  const BodyProportion templ = TemplateProportion();
  for (int j = 1; j < kNumJoints; ++j) {
    EXPECT_NEAR(BoneLength(t->templ, 0, j), templ.bone_length[j], 1e-12)
        << kJointNames[j];
  }
  // Foreshortening survives: a half-length bone stays half the template one.
  s = testing::RandomPoses(&rng, body, 1, CoordinateSpace::kWorld);
  t = u->ToTemplate(s);
  ASSERT_TRUE(t.ok());
  for (int j = 1; j < kNumJoints; ++j) {
    EXPECT_NEAR(BoneLength(t->templ, 0, j) / templ.bone_length[j],
                BoneLength(s, 0, j) / body.bone_length[j], 1e-9);
  }
}

TEST(Unify, ImageSpaceIsFlippedToYUp) {
  BodyProportion body = TemplateProportion();
  auto u = Unifier::Create(body);
  ASSERT_TRUE(u.ok());
  SkeletonSequence s;
  s.space = CoordinateSpace::kImage;
  s.Resize(1);
  s.confidence.setOnes();
  s.set(0, 0, {100, 200});
  for (int j = 1; j < kNumJoints; ++j) {  // every bone points up on screen
    s.set(0, j,
          s.at(0, kJointParents[j]) + Eigen::Vector2d(0, -body.bone_length[j]));
  }
  auto t = u->ToTemplate(s);
  ASSERT_TRUE(t.ok());
  EXPECT_GT(t->templ.at(0, Index(Joint::kHead)).y(), 0);
  EXPECT_EQ(t->root(0, 0), 100);
  EXPECT_EQ(t->root(0, 1), 200);
}

TEST(Unify, MissingPointMakesItsSubtreeMissing) {
  std::mt19937 rng(15);
  const BodyProportion body = testing::RandomProportion(&rng, 10);
  auto u = Unifier::Create(body);
  ASSERT_TRUE(u.ok());
  SkeletonSequence s =
      testing::RandomPoses(&rng, body, 3, CoordinateSpace::kWorld);
  const double nan = std::nan("");
  s.set(0, Index(Joint::kLShoulder), {nan, nan});
  s.confidence(0, Index(Joint::kLShoulder)) = 0;
  s.set(1, Index(Joint::kPelvis), {nan, nan});
  s.confidence(1, Index(Joint::kPelvis)) = 0;
  auto t = u->ToTemplate(s);
  ASSERT_TRUE(t.ok());
  ASSERT_TRUE(ValidateSequence(t->templ).ok());
  for (Joint j : {Joint::kLShoulder, Joint::kLElbow, Joint::kLWrist}) {
    EXPECT_TRUE(std::isnan(t->templ.points(0, 2 * Index(j))));
    EXPECT_EQ(t->templ.confidence(0, Index(j)), 0);
  }
  EXPECT_FALSE(std::isnan(t->templ.points(0, 2 * Index(Joint::kRWrist))));
  EXPECT_TRUE(t->templ.points.row(1).array().isNaN().all());  // no pelvis
  EXPECT_FALSE(t->templ.points.row(2).array().isNaN().any());
  auto back = u->FromTemplate(*t);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(std::isnan(back->points(0, 2 * Index(Joint::kLWrist))));
  EXPECT_NEAR(back->points(2, 7), s.points(2, 7), 1e-9);
}

TEST(Unify, FromTemplatePointsUsesGivenRootAndTargetProportions) {
  std::mt19937 rng(16);
  const BodyProportion src = testing::RandomProportion(&rng, 30);
  const BodyProportion tgt = testing::RandomProportion(&rng, 70);
  auto us = Unifier::Create(src);
  auto ut = Unifier::Create(tgt);
  ASSERT_TRUE(us.ok() && ut.ok());
  SkeletonSequence s =
      testing::RandomPoses(&rng, src, 5, CoordinateSpace::kImage);
  auto t = us->ToTemplate(s);
  ASSERT_TRUE(t.ok());
  auto out =
      ut->FromTemplatePoints(t->templ.points, t->root, CoordinateSpace::kImage);
  ASSERT_TRUE(out.ok()) << out.status();
  for (int f = 0; f < 5; ++f) {
    EXPECT_NEAR((out->at(f, 0) - s.at(f, 0)).norm(), 0, 1e-9);  // source root
    for (int j = 1; j < kNumJoints;
         ++j) {  // same foreshortening, target length
      EXPECT_NEAR(BoneLength(*out, f, j) / tgt.bone_length[j],
                  BoneLength(s, f, j) / src.bone_length[j], 1e-9);
    }
  }
  EXPECT_THAT(
      std::string(ut->FromTemplatePoints(t->templ.points, t->root.topRows(2),
                                         CoordinateSpace::kImage)
                      .status()
                      .message()),
      HasSubstr("root must be 5 by 2"));
}

TEST(Unify, CreateRejectsInvalidProportion) {
  BodyProportion p = TemplateProportion();
  p.bone_length[Index(Joint::kRElbow)] = 0;
  auto u = Unifier::Create(p);
  ASSERT_FALSE(u.ok());
  EXPECT_THAT(std::string(u.status().message()),
              HasSubstr("bone r_elbow -> r_shoulder"));
}

TEST(Unify, ToTemplateRejectsTemplateInput) {
  auto u = Unifier::Create(TemplateProportion());
  SkeletonSequence s;
  s.space = CoordinateSpace::kTemplate;
  s.Resize(1);
  EXPECT_FALSE(u->ToTemplate(s).ok());
}

TEST(Proportion, EstimateTakesNearestRankPercentileOfObservedLengths) {
  std::mt19937 rng(17);
  const BodyProportion body = testing::RandomProportion(&rng, 20);
  SkeletonSequence s =
      testing::RandomPoses(&rng, body, 200, CoordinateSpace::kWorld, 0.1);
  auto est = EstimateProportion(s);
  ASSERT_TRUE(est.ok()) << est.status();
  for (int j = 1; j < kNumJoints; ++j) {
    int below = 0, observed = 0, equal = 0;
    for (int f = 0; f < s.num_frames(); ++f) {
      const double l = BoneLength(s, f, j);
      if (std::isnan(l)) continue;
      ++observed;
      below += l <= est->bone_length[j];
      equal += l == est->bone_length[j];
    }
    EXPECT_GE(equal, 1) << kJointNames[j];  // a real frame's length
    EXPECT_GE(below, std::ceil(0.9 * observed));
    EXPECT_LT(below - equal, std::ceil(0.9 * observed));
    EXPECT_LE(est->bone_length[j],
              body.bone_length[j]);  // never above the true one
  }
}

TEST(Proportion, EstimateRejectsUnobservedAndZeroBones) {
  std::mt19937 rng(18);
  const BodyProportion body = testing::RandomProportion(&rng, 20);
  SkeletonSequence s =
      testing::RandomPoses(&rng, body, 10, CoordinateSpace::kWorld);
  SkeletonSequence unseen = s;
  unseen.points.col(2 * Index(Joint::kHead)).setConstant(std::nan(""));
  unseen.points.col(2 * Index(Joint::kHead) + 1).setConstant(std::nan(""));
  unseen.confidence.col(Index(Joint::kHead)).setZero();
  EXPECT_THAT(
      std::string(EstimateProportion(unseen).status().message()),
      HasSubstr(std::string("bone head -> ") +
                std::string(kJointNames[kJointParents[Index(Joint::kHead)]]) +
                " is never observed"));
  SkeletonSequence zero = s;
  for (int f = 0; f < zero.num_frames(); ++f) {
    zero.set(f, Index(Joint::kRKnee), zero.at(f, Index(Joint::kRHip)));
  }
  EXPECT_THAT(std::string(EstimateProportion(zero).status().message()),
              HasSubstr("bone r_knee -> r_hip has length ~0"));
}

TEST(Proportion, FromPoseAndJsonRoundTrip) {
  std::mt19937 rng(19);
  const BodyProportion body = testing::RandomProportion(&rng, 20);
  SkeletonSequence s =
      testing::RandomPoses(&rng, body, 3, CoordinateSpace::kWorld);
  auto p = ProportionFromPose(s, 1);
  ASSERT_TRUE(p.ok());
  for (int j = 1; j < kNumJoints; ++j)
    EXPECT_EQ(p->bone_length[j], BoneLength(s, 1, j));
  EXPECT_FALSE(ProportionFromPose(s, 3).ok());
  auto back = BodyProportionFromJson(
      nlohmann::json::parse(BodyProportionToJson(*p).dump()));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->bone_length, p->bone_length);
  nlohmann::json j = BodyProportionToJson(*p);
  j["bone_length"].erase("l_wrist");
  EXPECT_THAT(std::string(BodyProportionFromJson(j).status().message()),
              HasSubstr("bone_length.l_wrist"));
  j = BodyProportionToJson(*p);
  j["bone_length"]["neck"] = -1;
  EXPECT_THAT(std::string(BodyProportionFromJson(j).status().message()),
              HasSubstr("bone neck -> thorax"));
}

}  // namespace
}  // namespace toonstyle
