// The fixed non-negative feature map (nnsf.md section 1, last bullet).
#include "core/skeleton/feature_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "core/skeleton/unify.h"
#include "tests/unit/skeleton/test_util.h"

namespace toonstyle {
namespace {

using ::testing::HasSubstr;

// Template postures of a random body at full bone length (any direction).
SkeletonSequence TemplatePoses(int frames, unsigned seed) {
  std::mt19937 rng(seed);
  const BodyProportion body = testing::RandomProportion(&rng, 40);
  SkeletonSequence s =
      testing::RandomPoses(&rng, body, frames, CoordinateSpace::kWorld);
  auto u = Unifier::Create(body);
  auto t = u->ToTemplate(s);
  return t->templ;
}

TEST(FeatureMap, DefaultsFitAnyHumanPoseAndAreNonNegative) {
  // Random directions for every bone include arms stretched straight up.
  const SkeletonSequence t = TemplatePoses(500, 21);
  auto x = ToFeatures(FeatureMap{}, t);
  ASSERT_TRUE(x.ok()) << x.status();
  EXPECT_EQ(x->rows(), 500);
  EXPECT_EQ(x->cols(), kFeatureDim);
  EXPECT_GE(x->minCoeff(), 0.0);
  EXPECT_LE(x->maxCoeff(), FeatureMap{}.max_value);
}

TEST(FeatureMap, FromFeaturesInvertsToFeatures) {
  const SkeletonSequence t = TemplatePoses(50, 22);
  FeatureMap m;
  m.scale = 2.5;
  m.max_value = 10;
  auto x = ToFeatures(m, t);
  ASSERT_TRUE(x.ok());
  EXPECT_LT((FromFeatures(m, *x) - t.points).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(FeatureMap, RejectsOutOfRangeAndMissingWithFrameAndJoint) {
  SkeletonSequence t = TemplatePoses(5, 23);
  t.points(3, 2 * Index(Joint::kRWrist) + 1) = 2.0;  // beyond offset 1.5
  auto x = ToFeatures(FeatureMap{}, t);
  ASSERT_FALSE(x.ok());
  EXPECT_THAT(std::string(x.status().message()),
              HasSubstr("frame 3, joint r_wrist, y = 2"));
  t = TemplatePoses(5, 23);
  t.points(1, 2 * Index(Joint::kLKnee)) = -1.6;
  EXPECT_THAT(std::string(ToFeatures(FeatureMap{}, t).status().message()),
              HasSubstr("frame 1, joint l_knee, x"));
  t = TemplatePoses(5, 23);
  t.set(4, Index(Joint::kHead), {std::nan(""), std::nan("")});
  t.confidence(4, Index(Joint::kHead)) = 0;
  EXPECT_THAT(std::string(ToFeatures(FeatureMap{}, t).status().message()),
              HasSubstr("frame 4, joint head is missing"));
  t = TemplatePoses(5, 23);
  t.space = CoordinateSpace::kImage;
  EXPECT_FALSE(ToFeatures(FeatureMap{}, t).ok());
}

TEST(FeatureMap, JsonRoundTripAndValidation) {
  FeatureMap m{0.75, 3.0, 4.5};
  auto back = FeatureMap::FromJson(nlohmann::json::parse(m.ToJson().dump()));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->offset, 0.75);
  EXPECT_EQ(back->scale, 3.0);
  EXPECT_EQ(back->max_value, 4.5);
  nlohmann::json j = m.ToJson();
  j["scale"] = 0;
  EXPECT_THAT(std::string(FeatureMap::FromJson(j).status().message()),
              HasSubstr("scale"));
  j.erase("scale");
  EXPECT_THAT(std::string(FeatureMap::FromJson(j).status().message()),
              HasSubstr("field \"scale\" missing"));
}

}  // namespace
}  // namespace toonstyle
