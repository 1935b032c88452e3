// BVH -> 17 key points: projection convention, mapping on three rig
// families (Bandai-1, CMU, Mixamo-like), overrides, clip-name labels.
#include "core/io/bvh_import.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "tests/support/shared_data.h"

namespace toonstyle::io {
namespace {

using ::testing::HasSubstr;

TEST(BvhImport, AzimuthNinetyMapsZToImageX) {
  const OrthoCamera side{.azimuth_deg = 90.0};
  const Eigen::Vector2d z = ProjectOrtho(side, 0.0, {0, 0, 1});
  EXPECT_NEAR(z.x(), 1.0, 1e-12);
  EXPECT_NEAR(z.y(), 0.0, 1e-12);
  const Eigen::Vector2d front = ProjectOrtho(OrthoCamera{}, 0.0, {2, 3, 5});
  EXPECT_TRUE(front.isApprox(Eigen::Vector2d(2, 3)));
  // Looking down from above: a point in front of the character drops.
  const OrthoCamera high{.elevation_deg = 30.0};
  EXPECT_LT(ProjectOrtho(high, 0.0, {0, 0, 1}).y(), 0.0);
  EXPECT_NEAR(ProjectOrtho(high, 0.0, {0, 1, 0}).y(), std::cos(M_PI / 6),
              1e-12);
}

TEST(BvhImport, DepthIsTowardTheViewerAndCompletesTheRotation) {
  // Front view: the character faces the camera (+z), so +z is nearer.
  EXPECT_NEAR(DepthOrtho(OrthoCamera{}, 0.0, {0, 0, 1}), 1.0, 1e-12);
  const OrthoCamera side{.azimuth_deg = 90.0};
  EXPECT_NEAR(DepthOrtho(side, 0.0, {1, 0, 0}), -1.0, 1e-12);
  // Projection and depth together are a rotation: lengths are kept.
  const OrthoCamera odd{.azimuth_deg = 37.0, .elevation_deg = 21.0};
  const Eigen::Vector3d p(3, -4, 7);
  const Eigen::Vector2d q = ProjectOrtho(odd, 11.0, p);
  const double d = DepthOrtho(odd, 11.0, p);
  EXPECT_NEAR(q.squaredNorm() + d * d, p.squaredNorm(), 1e-9);
}

double Dist(const SkeletonSequence& s, int f, Joint a, Joint b) {
  return (s.at(f, Index(a)) - s.at(f, Index(b))).norm();
}

// Anatomy a front view of any upright person shows, checked on every
// `step`-th frame (inequalities, no per-file numbers).
void ExpectPlausibleFrontView(const BvhImport& im, const std::string& what) {
  const SkeletonSequence& s = im.sequence;
  ASSERT_GT(s.num_frames(), 0) << what;
  EXPECT_FALSE(s.points.hasNaN()) << what;
  EXPECT_EQ(s.confidence.minCoeff(), 1.0) << what;
  for (int f = 0; f < s.num_frames(); f += 10) {
    auto y = [&](Joint j) { return s.at(f, Index(j)).y(); };
    auto x = [&](Joint j) { return s.at(f, Index(j)).x(); };
    EXPECT_GT(y(Joint::kHead), y(Joint::kPelvis)) << what << " frame " << f;
    EXPECT_GT(y(Joint::kThorax), y(Joint::kSpine)) << what << " frame " << f;
    EXPECT_GT(y(Joint::kSpine), y(Joint::kPelvis)) << what << " frame " << f;
    EXPECT_GT(y(Joint::kPelvis), y(Joint::kLAnkle)) << what << " frame " << f;
    EXPECT_GT(y(Joint::kPelvis), y(Joint::kRAnkle)) << what << " frame " << f;
    // Front view: the character's left is on image +x.
    EXPECT_GT(x(Joint::kLShoulder), x(Joint::kRShoulder))
        << what << " frame " << f;
    EXPECT_GT(x(Joint::kLHip), x(Joint::kRHip)) << what << " frame " << f;
  }
  // Chains run outward from the trunk (frame 0 rest-like pose).
  for (auto [tip, mid] : {std::pair{Joint::kLWrist, Joint::kLElbow},
                          std::pair{Joint::kRWrist, Joint::kRElbow}}) {
    EXPECT_GT(Dist(s, 0, tip, Joint::kThorax), Dist(s, 0, mid, Joint::kThorax))
        << what;
  }
  for (auto [tip, mid] : {std::pair{Joint::kLAnkle, Joint::kLKnee},
                          std::pair{Joint::kRAnkle, Joint::kRKnee}}) {
    EXPECT_GT(Dist(s, 0, tip, Joint::kPelvis), Dist(s, 0, mid, Joint::kPelvis))
        << what;
  }
}

absl::StatusOr<BvhImport> Import(const std::string& path,
                                 BvhImportOptions options = {}) {
  absl::StatusOr<BvhClip> clip = ReadBvhFile(path);
  if (!clip.ok()) return clip.status();
  return ImportBvh(*clip, options);
}

// A walk seen from the front: each foot is in front of the other in turn.
TEST(BvhImport, AWalksDepthPutsEachFootInFrontInTurn) {
  const std::string file = TOONSTYLE_SHARED_FILE("data/bandai1/dataset-1_walk_normal_001.bvh");
  BvhImportOptions options;
  options.camera.relative_to_facing = true;
  absl::StatusOr<BvhImport> im = Import(file, options);
  ASSERT_TRUE(im.ok()) << im.status();
  ASSERT_EQ(im->depth.rows(), im->sequence.num_frames());
  ASSERT_EQ(im->depth.cols(), kNumJoints);
  EXPECT_TRUE(im->depth.allFinite());
  int left_ahead = 0, right_ahead = 0;
  for (int f = 0; f < im->depth.rows(); ++f) {
    const double ahead = im->depth(f, Index(Joint::kLAnkle)) - im->depth(f, Index(Joint::kRAnkle));
    if (ahead > 5) ++left_ahead;   // cm
    if (ahead < -5) ++right_ahead;
  }
  EXPECT_GT(left_ahead, im->depth.rows() / 10);
  EXPECT_GT(right_ahead, im->depth.rows() / 10);
}

TEST(BvhImport, BandaiClipMapsToPlausibleSeventeenPoints) {
  const std::string file = TOONSTYLE_SHARED_FILE(
      "data/bandai1/dataset-1_walk_normal_001.bvh");
  BvhImportOptions options;
  options.camera.relative_to_facing = true;
  options.character = "normal";
  absl::StatusOr<BvhImport> im = Import(file, options);
  ASSERT_TRUE(im.ok()) << im.status();
  EXPECT_EQ(im->mapping.at("pelvis"), "Hips");
  EXPECT_EQ(im->mapping.at("thorax"), "Chest");
  EXPECT_EQ(im->mapping.at("l_shoulder"), "UpperArm_L");
  EXPECT_EQ(im->mapping.at("r_wrist"), "Hand_R");
  EXPECT_EQ(im->mapping.at("l_knee"), "LowerLeg_L");
  EXPECT_EQ(im->mapping.at("spine"), "Spine");
  EXPECT_NEAR(im->sequence.fps, 30.0, 1e-3);  // Frame Time 0.033333
  EXPECT_EQ(im->sequence.space, CoordinateSpace::kWorld);
  EXPECT_EQ(im->sequence.unit, "cm");
  EXPECT_EQ(im->sequence.character, "normal");
  ExpectPlausibleFrontView(*im, file);
}

TEST(BvhImport, CmuJumpingJacksMapsUpperArmNotCollar) {
  const std::string file =
      TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh/jumping_jacks.bvh");
  BvhImportOptions options;
  options.camera.relative_to_facing = true;
  absl::StatusOr<BvhImport> im = Import(file, options);
  ASSERT_TRUE(im.ok()) << im.status();
  EXPECT_EQ(im->mapping.at("l_shoulder"), "LeftShoulder");
  EXPECT_EQ(im->mapping.at("l_elbow"), "LeftElbow");
  EXPECT_EQ(im->mapping.at("l_wrist"), "LeftWrist");
  EXPECT_EQ(im->mapping.at("l_hip"), "LeftHip");
  EXPECT_EQ(im->mapping.at("r_ankle"), "RightAnkle");
  EXPECT_EQ(im->mapping.at("thorax"), "Chest2");
  EXPECT_EQ(im->mapping.at("neck"), "Neck");
  EXPECT_EQ(im->mapping.at("pelvis"), "Hips");
  ExpectPlausibleFrontView(*im, file);
}

TEST(BvhImport, MixamoLikeDabIsZUpAndMapsArmJoints) {
  const std::string file =
      TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh/dab.bvh");
  BvhImportOptions options;
  options.camera.relative_to_facing = true;
  absl::StatusOr<BvhImport> im = Import(file, options);
  ASSERT_TRUE(im.ok()) << im.status();
  EXPECT_EQ(im->mapping.at("l_shoulder"), "LeftArm");
  EXPECT_EQ(im->mapping.at("l_elbow"), "LeftForeArm");
  EXPECT_EQ(im->mapping.at("r_wrist"), "RightHand");
  EXPECT_EQ(im->mapping.at("thorax"), "Spine3");
  EXPECT_EQ(im->mapping.at("head"), "Head_End");
  bool detected_z = false;
  for (const std::string& w : im->warnings) {
    detected_z |= w.find("up axis detected as Z") != std::string::npos;
  }
  EXPECT_TRUE(detected_z);
  ExpectPlausibleFrontView(*im, file);
}

TEST(BvhImport, FacingCorrectionTurnsABackViewToTheFront) {
  const std::string file =
      TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh/jumping_jacks.bvh");
  absl::StatusOr<BvhClip> clip = ReadBvhFile(file);
  ASSERT_TRUE(clip.ok());
  BvhImportOptions options;
  options.camera.relative_to_facing = true;
  options.camera.azimuth_deg = 180.0;  // from behind: left appears on -x
  absl::StatusOr<BvhImport> back = ImportBvh(*clip, options);
  ASSERT_TRUE(back.ok());
  const SkeletonSequence& s = back->sequence;
  EXPECT_LT(s.at(0, Index(Joint::kLShoulder)).x(),
            s.at(0, Index(Joint::kRShoulder)).x());
}

TEST(BvhImport, JointMapOverrideChangesTheMapping) {
  const std::string file = TOONSTYLE_SHARED_FILE(
      "data/bandai1/dataset-1_walk_normal_001.bvh");
  absl::StatusOr<BvhClip> clip = ReadBvhFile(file);
  ASSERT_TRUE(clip.ok());
  BvhImportOptions options;
  options.joint_map = {{"thorax", "Neck"}, {"l_wrist", "LowerArm_L"}};
  absl::StatusOr<BvhImport> im = ImportBvh(*clip, options);
  ASSERT_TRUE(im.ok()) << im.status();
  EXPECT_THAT(im->mapping.at("thorax"), HasSubstr("Neck"));
  // The chain follows the override: elbow = the overridden wrist's parent.
  EXPECT_EQ(im->mapping.at("l_elbow"), "UpperArm_L");
  absl::StatusOr<BvhImport> plain = ImportBvh(*clip, {});
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(im->sequence.at(0, Index(Joint::kThorax))
                   .isApprox(plain->sequence.at(0, Index(Joint::kThorax))));

  options.joint_map = {{"head", "NoSuchJoint"}};
  absl::StatusOr<BvhImport> bad = ImportBvh(*clip, options);
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(std::string(bad.status().message()),
              HasSubstr("'NoSuchJoint' is not a joint"));
  options.joint_map = {{"nose", "Head"}};
  EXPECT_FALSE(ImportBvh(*clip, options).ok());
}

TEST(BvhImport, MissingHandIsAnErrorNamingTheKeyPoint) {
  const std::string text =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 0\n"
      " End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 0\n"
      "Frame Time: 0.1\n";
  absl::StatusOr<BvhClip> clip = ParseBvh(text, "tiny");
  ASSERT_TRUE(clip.ok()) << clip.status();
  absl::StatusOr<BvhImport> im = ImportBvh(*clip, {});
  ASSERT_FALSE(im.ok());
  EXPECT_THAT(std::string(im.status().message()), HasSubstr("'l_wrist'"));
}

TEST(BvhImport, LabeledClipNameSplitsFromTheRight) {
  absl::StatusOr<ClipLabels> l =
      ParseLabeledClipName("dataset-1_walk-left_not-confident_002");
  ASSERT_TRUE(l.ok()) << l.status();
  EXPECT_EQ(l->prefix, "dataset-1");
  EXPECT_EQ(l->content, "walk-left");
  EXPECT_EQ(l->style, "not-confident");
  EXPECT_EQ(l->take, "002");
  l = ParseLabeledClipName("my_set_bow_happy_1");
  ASSERT_TRUE(l.ok());
  EXPECT_EQ(l->prefix, "my_set");
  EXPECT_EQ(l->content, "bow");
  EXPECT_FALSE(ParseLabeledClipName("walk_happy_001").ok());
  EXPECT_FALSE(ParseLabeledClipName("a__b_c").ok());
}

}  // namespace
}  // namespace toonstyle::io

namespace toonstyle::io {
namespace {

// Every shared clip maps without error; frame 0 (a standing start) is
// upright and front-facing.
TEST(BvhImport, EverySharedClipMapsUprightAndFrontFacing) {
  const std::string bandai = TOONSTYLE_SHARED_FILE("data/bandai1");
  const std::string ad = TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh");
  int clips = 0;
  for (const std::string& dir : {bandai, ad}) {
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      if (e.path().extension() != ".bvh") continue;
      absl::StatusOr<BvhClip> clip = ReadBvhFile(e.path().string());
      ASSERT_TRUE(clip.ok()) << clip.status();
      BvhImportOptions options;
      options.camera.relative_to_facing = true;
      absl::StatusOr<BvhImport> im = ImportBvh(*clip, options);
      ASSERT_TRUE(im.ok()) << im.status();
      const SkeletonSequence& s = im->sequence;
      EXPECT_FALSE(s.points.hasNaN()) << e.path();
      EXPECT_GT(s.at(0, Index(Joint::kHead)).y(),
                s.at(0, Index(Joint::kPelvis)).y()) << e.path();
      EXPECT_GT(s.at(0, Index(Joint::kLShoulder)).x(),
                s.at(0, Index(Joint::kRShoulder)).x()) << e.path();
      ++clips;
    }
  }
  EXPECT_EQ(clips, 179);
}

}  // namespace
}  // namespace toonstyle::io
