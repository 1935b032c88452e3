// BVH parser and forward kinematics: real clips keep bone lengths, malformed
// files are rejected with a message naming the problem and the line.
#include "core/io/bvh.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/shared_data.h"

namespace toonstyle::io {
namespace {

using ::testing::HasSubstr;

constexpr double kBoneRelTol = 1e-6;

// True when joint j's position channels (if any) hold one value per
// channel over the whole clip, i.e. its translation is a fixed bone.
bool HasFixedTranslation(const BvhClip& clip, int j) {
  const BvhSkeleton& sk = clip.skeleton;
  for (size_t c = 0; c < sk.channels[j].size(); ++c) {
    if (static_cast<int>(sk.channels[j][c]) >= 3) continue;  // rotation
    const auto col = clip.motion.values.col(sk.first_channel[j] + c);
    if (col.maxCoeff() - col.minCoeff() > 1e-9 * (1 + col.cwiseAbs().maxCoeff()))
      return false;
  }
  return true;
}

// Every bone (joint to parent) keeps its frame-0 length in every frame.
// Joints whose position channels animate (the moving roots) are not bones;
// at most two per clip may be skipped, so the check cannot go vacuous.
void ExpectRigidBones(const BvhClip& clip) {
  ASSERT_GT(clip.motion.num_frames(), 0) << clip.name;
  const Eigen::Matrix3Xd first = ForwardKinematics(clip, 0);
  const auto& parents = clip.skeleton.parents;
  const double scale = (first.rowwise().maxCoeff() -
                        first.rowwise().minCoeff()).norm();
  std::vector<bool> bone(clip.skeleton.num_joints());
  int skipped = 0;
  for (int j = 0; j < clip.skeleton.num_joints(); ++j) {
    bone[j] = parents[j] >= 0 && HasFixedTranslation(clip, j);
    skipped += parents[j] >= 0 && !bone[j];
  }
  EXPECT_LE(skipped, 2) << clip.name;
  for (int f = 1; f < clip.motion.num_frames(); ++f) {
    const Eigen::Matrix3Xd pose = ForwardKinematics(clip, f);
    for (int j = 0; j < clip.skeleton.num_joints(); ++j) {
      if (!bone[j]) continue;
      const double l0 = (first.col(j) - first.col(parents[j])).norm();
      const double l = (pose.col(j) - pose.col(parents[j])).norm();
      // Relative to the bone, with a floor for zero-length connectors.
      ASSERT_NEAR(l, l0, kBoneRelTol * std::max(l0, 1e-3 * scale))
          << clip.name << " frame " << f << " joint "
          << clip.skeleton.names[j];
    }
  }
}

std::vector<std::string> BvhFilesIn(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".bvh") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(Bvh, BandaiClipsKeepBoneLengthsInEveryFrame) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/bandai1");
  const std::vector<std::string> files = BvhFilesIn(dir);
  EXPECT_EQ(files.size(), 174u);
  for (const std::string& file : files) {
    absl::StatusOr<BvhClip> clip = ReadBvhFile(file);
    ASSERT_TRUE(clip.ok()) << clip.status();
    for (int j = 0; j < clip->skeleton.num_joints(); ++j) {
      if (clip->skeleton.is_end_site[j]) continue;
      ASSERT_EQ(clip->skeleton.channels[j].size(), 6u) << file;
    }
    ExpectRigidBones(*clip);
  }
}

TEST(Bvh, AnimatedDrawingsClipsKeepBoneLengthsInEveryFrame) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh");
  const std::vector<std::string> files = BvhFilesIn(dir);
  EXPECT_EQ(files.size(), 5u);
  for (const std::string& file : files) {
    absl::StatusOr<BvhClip> clip = ReadBvhFile(file);
    ASSERT_TRUE(clip.ok()) << clip.status();
    ExpectRigidBones(*clip);
  }
}

TEST(Bvh, JumpingJacksHeaderIsParsed) {
  const std::string file =
      TOONSTYLE_SHARED_FILE("data/animated_drawings/bvh/jumping_jacks.bvh");
  absl::StatusOr<BvhClip> clip = ReadBvhFile(file);
  ASSERT_TRUE(clip.ok()) << clip.status();
  EXPECT_EQ(clip->name, "jumping_jacks");
  EXPECT_EQ(clip->motion.num_frames(), 125);
  EXPECT_NEAR(clip->motion.frame_time, 0.03333, 1e-12);
  const std::optional<int> toe_end = clip->skeleton.Find("LeftToe_End");
  ASSERT_TRUE(toe_end.has_value());
  EXPECT_TRUE(clip->skeleton.is_end_site[*toe_end]);
  EXPECT_EQ(clip->skeleton.channels[0].size(), 6u);
}

// A root with 3 rotation channels in `order` and one child 1 unit along +X.
std::string TwoJointBvh(const std::string& order, const std::string& row) {
  return "HIERARCHY\nROOT A\n{\n  OFFSET 0 0 0\n  CHANNELS 3 " + order +
         "\n  JOINT B\n  {\n    OFFSET 1 0 0\n    CHANNELS 0\n"
         "    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}\n"
         "MOTION\nFrames: 1\nFrame Time: 0.5\n" + row + "\n";
}

TEST(Bvh, RotationOrderFollowsTheChannelList) {
  // The same three angles (90, 0, 90) in two channel orders.
  absl::StatusOr<BvhClip> zxy =
      ParseBvh(TwoJointBvh("Zrotation Xrotation Yrotation", "90 0 90"), "t");
  absl::StatusOr<BvhClip> xyz =
      ParseBvh(TwoJointBvh("Xrotation Yrotation Zrotation", "90 0 90"), "t");
  ASSERT_TRUE(zxy.ok()) << zxy.status();
  ASSERT_TRUE(xyz.ok()) << xyz.status();
  // ZXY: R = Rz(90) Rx(0) Ry(90); R (1,0,0) = Rz(90) (0,0,-1) = (0,0,-1).
  EXPECT_TRUE(ForwardKinematics(*zxy, 0).col(1).isApprox(
      Eigen::Vector3d(0, 0, -1), 1e-12));
  // XYZ: R = Rx(90) Ry(0) Rz(90); R (1,0,0) = Rx(90) (0,1,0) = (0,0,1).
  EXPECT_TRUE(ForwardKinematics(*xyz, 0).col(1).isApprox(
      Eigen::Vector3d(0, 0, 1), 1e-12));
  // End site (0,1,0) below B: ZXY: Rz(90) Ry(90) (0,1,0) = (-1,0,0).
  EXPECT_TRUE(ForwardKinematics(*zxy, 0).col(2).isApprox(
      Eigen::Vector3d(-1, 0, -1), 1e-12));
  // The rest pose ignores the channels.
  EXPECT_TRUE(ForwardKinematics(*zxy, -1).col(1).isApprox(
      Eigen::Vector3d(1, 0, 0), 1e-12));
}

TEST(Bvh, PositionChannelsReplaceTheOffsetOnAnyJoint) {
  const std::string text =
      "HIERARCHY\nROOT A\n{\n OFFSET 100 100 100\n"
      " CHANNELS 3 Xposition Yposition Zposition\n"
      " JOINT B\n {\n  OFFSET 1 0 0\n  CHANNELS 4 Yrotation Xposition "
      "Yposition Zposition\n  End Site\n  {\n   OFFSET 0 0 2\n  }\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: .04\n5 6 7 90 0 3 0\n";
  absl::StatusOr<BvhClip> clip = ParseBvh(text, "t");
  ASSERT_TRUE(clip.ok()) << clip.status();
  const Eigen::Matrix3Xd p = ForwardKinematics(*clip, 0);
  EXPECT_TRUE(p.col(0).isApprox(Eigen::Vector3d(5, 6, 7)));
  EXPECT_TRUE(p.col(1).isApprox(Eigen::Vector3d(5, 9, 7)));
  // B's Ry(90) turns the end site's +Z offset into +X.
  EXPECT_TRUE(p.col(2).isApprox(Eigen::Vector3d(7, 9, 7)));
  EXPECT_EQ(clip->skeleton.names[2], "B_End");
}

struct Broken {
  std::string what;
  std::string text;
  std::string message;
};

std::string Header(const std::string& channels = "CHANNELS 3 Xrotation "
                                                 "Yrotation Zrotation") {
  return "HIERARCHY\nROOT A\n{\n  OFFSET 0 0 0\n  " + channels +
         "\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\n";
}

TEST(Bvh, MalformedInputIsRejectedWithLineAndReason) {
  const std::vector<Broken> cases = {
      {"truncated", Header() + "MOTION\nFrames: 3\nFrame Time: 0.1\n1 2 3\n"
                               "4 5 6\n",
       "truncated motion"},
      {"bad channel", Header("CHANNELS 3 Xrotation Wrotation Zrotation") +
                          "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3\n",
       "t.bvh:5: joint 'A': unknown channel name 'Wrotation'"},
      {"wrong channel count", Header("CHANNELS 4 Xrotation Yrotation "
                                     "Zrotation") +
                                  "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3\n",
       "CHANNELS 4 lists only 3"},
      {"missing brace",
       "HIERARCHY\nROOT A\n{\n  OFFSET 0 0 0\n  CHANNELS 0\n  End Site\n  {\n"
       "    OFFSET 0 1 0\n  }\nMOTION\nFrames: 0\nFrame Time: 0.1\n",
       "unbalanced braces: joint 'A' opened at line 2 is not closed"},
      {"extra brace", Header() + "}\nMOTION\nFrames: 0\nFrame Time: 0.1\n",
       "t.bvh:11: unbalanced braces"},
      {"non-numeric", Header() + "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n"
                                 "4 five 6\n",
       "t.bvh:15: frame 1: non-numeric value 'five'"},
      {"nan", Header() + "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 nan 6\n",
       "t.bvh:15: frame 1: non-finite value 'nan'"},
      {"inf offset", "HIERARCHY\nROOT A\n{\n  OFFSET 0 inf 0\n}\n",
       "t.bvh:4: OFFSET of 'A': non-finite"},
      {"short row", Header() + "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n",
       "t.bvh:15: frame 1: 2 values, expected 3"},
      {"long row", Header() + "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 4\n",
       "t.bvh:14: frame 0: more than 3 values"},
      {"absurd frames", Header() + "MOTION\nFrames: 99999999999\nFrame Time: "
                                   "0.1\n",
       "exceeds the limit"},
      {"huge frames", Header() + "MOTION\nFrames: 9000000\nFrame Time: 0.1\n"
                                 "1 2 3\n",
       "truncated motion: Frames: 9000000"},
      {"unknown token", Header("CHANNLES 3 Xrotation Yrotation Zrotation"),
       "t.bvh:5: unknown token 'CHANNLES' in joint 'A'"},
      {"bad frame time", Header() + "MOTION\nFrames: 1\nFrame Time: x\n1 2 3\n",
       "t.bvh:13: Frame Time: 'x'"},
      {"extra rows", Header() + "MOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3\n"
                                "4 5 6\n",
       "more motion rows than Frames: 1"},
      {"no hierarchy", "ROOT A\n", "t.bvh:1: expected 'HIERARCHY'"},
      {"empty", "", "expected 'HIERARCHY'"},
  };
  for (const Broken& c : cases) {
    absl::StatusOr<BvhClip> clip = ParseBvh(c.text, "t.bvh");
    ASSERT_FALSE(clip.ok()) << c.what;
    EXPECT_EQ(clip.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(clip.status().message()), HasSubstr(c.message))
        << c.what;
  }
}

TEST(Bvh, TooManyJointsIsRejected) {
  std::string text = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\n";
  for (int i = 1; i <= kMaxBvhJoints; ++i) {
    text += "JOINT J" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  }
  absl::StatusOr<BvhClip> clip = ParseBvh(text, "deep.bvh");
  ASSERT_FALSE(clip.ok());
  EXPECT_THAT(std::string(clip.status().message()),
              HasSubstr("more than 1000 joints"));
}

TEST(Bvh, MissingFileIsNotFound) {
  EXPECT_EQ(ReadBvhFile("/nonexistent/x.bvh").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace toonstyle::io
