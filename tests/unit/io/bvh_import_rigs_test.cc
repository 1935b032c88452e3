// BVH -> 17 key points on rigs the tests write themselves
// (tests/support/bvh_rig.h): the CMU rig of the cgspeed conversions
// (zero-length LHipJoint, LowerBack, Neck and LeftShoulder connectors,
// finger and toe joints), the same rig Z-up, a rig with four spine joints,
// a rig without a neck, and rigs where a key point cannot be placed away
// from its parent key point.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "core/io/bvh_import.h"
#include "core/skeleton/unify.h"
#include "tests/support/bvh_rig.h"

namespace toonstyle::io {
namespace {

using ::testing::HasSubstr;
using ::toonstyle::testing::CmuRig;
using ::toonstyle::testing::FourSpineRig;
using ::toonstyle::testing::Rig;

// Every bone of the 17-point tree must be longer than this fraction of the
// body height on every frame (the shortest real bone of these rigs is ~7%).
constexpr double kMinBoneFraction = 0.03;
constexpr int kFrames = 8;  // Rig::Text's default motion

absl::StatusOr<BvhImport> ImportFront(const BvhClip& clip) {
  BvhImportOptions options;
  options.camera.relative_to_facing = true;
  return ImportBvh(clip, options);
}

// Upright and front-facing on every frame, and no bone of the 17-point tree
// shorter than kMinBoneFraction of the frame-0 body height on any frame (so
// the proportion estimate downstream succeeds).
void ExpectUprightWithRealBones(const BvhImport& im) {
  const SkeletonSequence& s = im.sequence;
  ASSERT_EQ(s.num_frames(), kFrames);
  ASSERT_FALSE(s.points.hasNaN());
  const absl::StatusOr<BodyProportion> proportion = EstimateProportion(s);
  EXPECT_TRUE(proportion.ok()) << proportion.status();
  double top = -INFINITY, bottom = INFINITY;
  for (int k = 0; k < kNumJoints; ++k) {
    top = std::max(top, s.at(0, k).y());
    bottom = std::min(bottom, s.at(0, k).y());
  }
  const double height = top - bottom;
  ASSERT_GT(height, 0);
  for (int f = 0; f < s.num_frames(); ++f) {
    auto y = [&](Joint j) { return s.at(f, Index(j)).y(); };
    for (auto [upper, lower] : {std::pair{Joint::kHead, Joint::kNeck},
                                std::pair{Joint::kNeck, Joint::kThorax},
                                std::pair{Joint::kThorax, Joint::kSpine},
                                std::pair{Joint::kSpine, Joint::kPelvis},
                                std::pair{Joint::kPelvis, Joint::kLKnee},
                                std::pair{Joint::kLKnee, Joint::kLAnkle},
                                std::pair{Joint::kPelvis, Joint::kRKnee},
                                std::pair{Joint::kRKnee, Joint::kRAnkle}}) {
      EXPECT_GT(y(upper), y(lower)) << kJointNames[Index(upper)] << " above "
                                    << kJointNames[Index(lower)] << ", frame "
                                    << f;
    }
    EXPECT_GT(s.at(f, Index(Joint::kLShoulder)).x(),
              s.at(f, Index(Joint::kRShoulder)).x()) << "frame " << f;
    for (int k = 1; k < kNumJoints; ++k) {
      const double length = (s.at(f, k) - s.at(f, kJointParents[k])).norm();
      EXPECT_GT(length, kMinBoneFraction * height)
          << "bone " << kJointNames[k] << " -> "
          << kJointNames[kJointParents[k]] << " on frame " << f << " ("
          << im.mapping.at(std::string(kJointNames[k])) << " -> "
          << im.mapping.at(std::string(kJointNames[kJointParents[k]])) << ")";
    }
  }
}

void ExpectMapping(const BvhImport& im,
                   const std::map<std::string, std::string>& expected) {
  for (const auto& [kp, joint] : expected) {
    EXPECT_EQ(im.mapping.at(kp), joint) << kp;
  }
}

bool HasWarning(const BvhImport& im, const std::string& text) {
  return std::any_of(im.warnings.begin(), im.warnings.end(),
                     [&](const std::string& w) {
                       return w.find(text) != std::string::npos;
                     });
}

// The status is NotFound and its message names the key point and joint_map.
void ExpectCannotPlace(const absl::StatusOr<BvhImport>& im,
                       const std::string& key_point) {
  ASSERT_FALSE(im.ok()) << "expected an error for " << key_point;
  EXPECT_EQ(im.status().code(), absl::StatusCode::kNotFound) << im.status();
  EXPECT_THAT(std::string(im.status().message()),
              HasSubstr("cannot place key point '" + key_point + "'"));
  EXPECT_THAT(std::string(im.status().message()),
              HasSubstr("joint_map[\"" + key_point + "\"]"));
}

const std::map<std::string, std::string> kCmuMapping = {
    {"pelvis", "Hips"},          {"l_hip", "LeftUpLeg"},
    {"l_knee", "LeftLeg"},       {"l_ankle", "LeftFoot"},
    {"r_hip", "RightUpLeg"},     {"r_ankle", "RightFoot"},
    {"spine", "Spine"},          {"thorax", "Spine1"},
    {"neck", "Neck1"},           {"head", "Head_End"},
    {"l_shoulder", "LeftArm"},   {"l_elbow", "LeftForeArm"},
    {"l_wrist", "LeftHand"},     {"r_shoulder", "RightArm"},
    {"r_wrist", "RightHand"}};

TEST(BvhImportRigs, CmuNeckSkipsTheZeroLengthNeckToNeck1) {
  absl::StatusOr<BvhImport> im = ImportFront(CmuRig().Clip());
  ASSERT_TRUE(im.ok()) << im.status();
  ExpectMapping(*im, kCmuMapping);
  EXPECT_NEAR(im->sequence.fps, 120.0, 1e-3);
  EXPECT_TRUE(im->warnings.empty()) << im->warnings.front();
  ExpectUprightWithRealBones(*im);
}

TEST(BvhImportRigs, CmuZUpMapsLikeYUpAndGivesTheSameSequence) {
  const Rig rig = CmuRig();
  absl::StatusOr<BvhImport> y_up = ImportFront(rig.Clip());
  absl::StatusOr<BvhImport> z_up = ImportFront(rig.Clip(/*z_up=*/true));
  ASSERT_TRUE(y_up.ok()) << y_up.status();
  ASSERT_TRUE(z_up.ok()) << z_up.status();
  ExpectMapping(*z_up, kCmuMapping);
  EXPECT_TRUE(HasWarning(*z_up, "up axis detected as Z"));
  EXPECT_NEAR(z_up->sequence.fps, 120.0, 1e-3);
  ExpectUprightWithRealBones(*z_up);
  // Same motion written in another frame: same image points.
  EXPECT_LT(
      (z_up->sequence.points - y_up->sequence.points).cwiseAbs().maxCoeff(),
      1e-6);
}

TEST(BvhImportRigs, FourSpineJointsMapThoraxToTheTopOne) {
  absl::StatusOr<BvhImport> im = ImportFront(FourSpineRig().Clip());
  ASSERT_TRUE(im.ok()) << im.status();
  ExpectMapping(*im, {{"pelvis", "Hips"},
                      {"spine", "Spine1"},  // nearest mid(Hips, Spine3)
                      {"thorax", "Spine3"},
                      {"neck", "Neck"},
                      {"head", "Head"},  // its End Site coincides with it
                      {"l_shoulder", "LeftArm"},
                      {"l_wrist", "LeftHand"},
                      {"r_elbow", "RightForeArm"},
                      {"l_ankle", "LeftFoot"},
                      {"r_ankle", "RightFoot"}});
  EXPECT_NEAR(im->sequence.fps, 120.0, 1e-3);
  ExpectUprightWithRealBones(*im);
}

TEST(BvhImportRigs, MissingNeckFallsBackToMidpointWithAWarning) {
  Rig rig = CmuRig();
  rig.Remove("Neck1");
  rig.Remove("Neck");  // Spine1 -> Head
  absl::StatusOr<BvhImport> im = ImportFront(rig.Clip());
  ASSERT_TRUE(im.ok()) << im.status();
  EXPECT_EQ(im->mapping.at("neck"), "midpoint(thorax, head)");
  EXPECT_EQ(im->mapping.at("thorax"), "Spine1");
  EXPECT_EQ(im->mapping.at("head"), "Head_End");
  EXPECT_TRUE(HasWarning(*im, "no 'neck' joint"));
  EXPECT_NEAR(im->sequence.fps, 120.0, 1e-3);
  ExpectUprightWithRealBones(*im);
}

TEST(BvhImportRigs, ZeroLengthNeckWithoutNeck1FallsBackToMidpoint) {
  Rig rig = CmuRig();
  rig.Remove("Neck1");  // Spine1 -> Neck (zero) -> Head
  absl::StatusOr<BvhImport> im = ImportFront(rig.Clip());
  ASSERT_TRUE(im.ok()) << im.status();
  EXPECT_EQ(im->mapping.at("neck"), "midpoint(thorax, head)");
  EXPECT_TRUE(HasWarning(*im, "'Neck' is at the thorax"));
  ExpectUprightWithRealBones(*im);
}

TEST(BvhImportRigs, ArmsHangingAtTheThoraxAreAnErrorNamingTheShoulder) {
  Rig rig = CmuRig();
  rig.SetOffset("LeftArm", {0, 0, 0});
  rig.SetOffset("RightArm", {0, 0, 0});
  absl::StatusOr<BvhImport> im = ImportFront(rig.Clip());
  ExpectCannotPlace(im, "l_shoulder");
  EXPECT_THAT(std::string(im.status().message()),
              HasSubstr("'LeftArm' is at the position of thorax 'Spine1'"));
}

TEST(BvhImportRigs, HeadAtTheThoraxIsAnErrorNamingTheHead) {
  Rig rig = CmuRig();
  rig.SetOffset("Neck1", {0, 0, 0});
  rig.SetOffset("Head", {0, 0, 0});
  rig.SetOffset("Head_End", {0, 0, 0});
  ExpectCannotPlace(ImportFront(rig.Clip()), "head");
}

TEST(BvhImportRigs, JointMapOntoACoincidingJointIsAnError) {
  BvhImportOptions options;
  options.joint_map = {{"neck", "Neck"}};  // at Spine1, the thorax
  ExpectCannotPlace(ImportBvh(CmuRig().Clip(), options), "neck");
}

}  // namespace
}  // namespace toonstyle::io
