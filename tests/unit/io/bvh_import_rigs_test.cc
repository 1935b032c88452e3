// BVH -> 17 key points on rigs the tests write themselves: the CMU rig of
// the cgspeed conversions (zero-length LHipJoint, LowerBack, Neck and
// LeftShoulder connectors, finger and toe joints), the same rig Z-up, a rig
// with four spine joints, a rig without a neck, and rigs where a key point
// cannot be placed away from its parent key point.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/bvh_import.h"
#include "core/skeleton/unify.h"

namespace toonstyle::io {
namespace {

using ::testing::HasSubstr;

// Every bone of the 17-point tree must be longer than this fraction of the
// body height on every frame (the shortest real bone of these rigs is ~7%).
constexpr double kMinBoneFraction = 0.03;
constexpr double kFrameTime = 0.00833333;  // 120 fps
constexpr int kFrames = 8;

// A skeleton written out as BVH text: joints in file order, parents first.
// End Sites are named "<parent>_End" as the parser names them.
class Rig {
 public:
  int Add(std::string name, const std::string& parent, Eigen::Vector3d offset,
          bool end_site = false) {
    nodes_.push_back({std::move(name), parent.empty() ? -1 : Index(parent),
                      offset, end_site});
    return static_cast<int>(nodes_.size()) - 1;
  }
  void End(const std::string& parent, Eigen::Vector3d offset) {
    Add(parent + "_End", parent, offset, /*end_site=*/true);
  }
  void SetOffset(const std::string& name, Eigen::Vector3d offset) {
    nodes_[Index(name)].offset = offset;
  }
  // Splices a joint out: its children hang from its parent, their offsets
  // extended by its own.
  void Remove(const std::string& name) {
    const int r = Index(name);
    for (Node& n : nodes_) {
      if (n.parent == r) {
        n.parent = nodes_[r].parent;
        n.offset += nodes_[r].offset;
      }
    }
    for (Node& n : nodes_) {
      if (n.parent > r) --n.parent;
    }
    nodes_.erase(nodes_.begin() + r);
  }

  // BVH text with kFrames frames of motion (every joint turning by up to
  // 12 degrees, the root walking). z_up writes the same motion Z-up: every
  // vector through (x, y, z) -> (x, -z, y) and the rotations conjugated,
  // Rz(a) Ry(b) Rx(c) -> Ry(-a) Rz(b) Rx(c), so importing it with the Z-up
  // correction must give the Y-up file's sequence.
  std::string Text(bool z_up = false) const {
    std::ostringstream out;
    out << "HIERARCHY\n";
    Write(0, 0, z_up, out);
    int joints = 0;
    for (const Node& n : nodes_) joints += n.end_site ? 0 : 1;
    out << "MOTION\nFrames: " << kFrames << "\nFrame Time: " << kFrameTime
        << "\n";
    for (int f = 0; f < kFrames; ++f) {
      const Eigen::Vector3d root(0.4 * f, 17.0 + 0.2 * std::sin(f), 0.3 * f);
      out << Vec(root, z_up);
      for (int j = 0; j < joints; ++j) {
        const double amp = j == 0 ? 5.0 : 12.0;
        const double a = amp * std::sin(0.7 * f + 1.3 * j);
        const double b = amp * std::sin(0.5 * f + 0.7 * j + 1.0);
        const double c = amp * std::sin(0.6 * f + 0.4 * j + 2.0);
        out << " " << (z_up ? -a : a) << " " << b << " " << c;
      }
      out << "\n";
    }
    return out.str();
  }

  BvhClip Clip(bool z_up = false) const {
    absl::StatusOr<BvhClip> clip = ParseBvh(Text(z_up), "rig");
    EXPECT_TRUE(clip.ok()) << clip.status();
    return clip.ok() ? *clip : BvhClip{};
  }

 private:
  struct Node {
    std::string name;
    int parent;
    Eigen::Vector3d offset;
    bool end_site;
  };
  int Index(const std::string& name) const {
    for (size_t i = 0; i < nodes_.size(); ++i) {
      if (nodes_[i].name == name) return static_cast<int>(i);
    }
    ADD_FAILURE() << "no joint " << name;
    return 0;
  }
  static std::string Vec(const Eigen::Vector3d& v, bool z_up) {
    std::ostringstream s;
    s << v.x() << " " << (z_up ? -v.z() : v.y()) << " "
      << (z_up ? v.y() : v.z());
    return s.str();
  }
  void Write(int i, int depth, bool z_up, std::ostringstream& out) const {
    const std::string pad(depth, ' ');
    const Node& n = nodes_[i];
    out << pad
        << (n.end_site ? "End Site" : (i == 0 ? "ROOT " : "JOINT ") + n.name)
        << "\n" << pad << "{\n" << pad << " OFFSET " << Vec(n.offset, z_up)
        << "\n";
    if (!n.end_site) {
      const char* rot = z_up ? "Yrotation Zrotation Xrotation"
                             : "Zrotation Yrotation Xrotation";
      out << pad << " CHANNELS "
          << (i == 0 ? "6 Xposition Yposition Zposition " : "3 ") << rot
          << "\n";
    }
    for (size_t c = 0; c < nodes_.size(); ++c) {
      if (nodes_[c].parent == i) {
        Write(static_cast<int>(c), depth + 1, z_up, out);
      }
    }
    out << pad << "}\n";
  }

  std::vector<Node> nodes_;
};

// The CMU skeleton as the cgspeed BVH conversions write it (offsets rounded
// from those files): several joints coincide.
Rig CmuRig() {
  Rig r;
  r.Add("Hips", "", {0, 0, 0});
  for (const double s : {1.0, -1.0}) {
    const std::string side = s > 0 ? "Left" : "Right";
    const std::string h = s > 0 ? "L" : "R";
    r.Add(h + "HipJoint", "Hips", {0, 0, 0});
    r.Add(side + "UpLeg", h + "HipJoint", {s * 1.65, -1.80, 0.62});
    r.Add(side + "Leg", side + "UpLeg", {s * 2.60, -7.14, 0});
    r.Add(side + "Foot", side + "Leg", {s * 2.49, -6.85, 0});
    r.Add(side + "ToeBase", side + "Foot", {s * 0.20, -0.54, 2.15});
    r.End(side + "ToeBase", {0, 0, 1.11});
  }
  r.Add("LowerBack", "Hips", {0, 0, 0});
  r.Add("Spine", "LowerBack", {0.03, 2.04, -0.19});
  r.Add("Spine1", "Spine", {0.06, 2.05, -0.04});
  r.Add("Neck", "Spine1", {0, 0, 0});
  r.Add("Neck1", "Neck", {-0.05, 1.75, 0.17});
  r.Add("Head", "Neck1", {0.10, 1.76, -0.12});
  r.End("Head", {0.04, 1.69, -0.14});
  for (const double s : {1.0, -1.0}) {
    const std::string side = s > 0 ? "Left" : "Right";
    r.Add(side + "Shoulder", "Spine1", {0, 0, 0});
    r.Add(side + "Arm", side + "Shoulder", {s * 3.36, 1.20, -0.31});
    r.Add(side + "ForeArm", side + "Arm", {s * 4.98, 0, 0});
    r.Add(side + "Hand", side + "ForeArm", {s * 3.48, 0, 0});
    r.Add(side + "FingerBase", side + "Hand", {s * 0.72, 0, 0});
    r.Add(side + "HandIndex1", side + "FingerBase", {s * 0.57, 0, 0});
    r.End(side + "HandIndex1", {s * 0.46, 0, 0});
    const std::string thumb = s > 0 ? "LThumb" : "RThumb";
    r.Add(thumb, side + "Hand", {0, 0, 0});
    r.End(thumb, {s * 0.47, 0, 0.47});
  }
  return r;
}

// A Mixamo-like rig with four spine joints, thumb/index fingers and toe
// joints; the head's End Site coincides with the head.
Rig FourSpineRig() {
  Rig r;
  r.Add("Hips", "", {0, 0, 0});
  for (const double s : {1.0, -1.0}) {
    const std::string side = s > 0 ? "Left" : "Right";
    r.Add(side + "UpLeg", "Hips", {s * 9, -6, 0});
    r.Add(side + "Leg", side + "UpLeg", {0, -42, 0});
    r.Add(side + "Foot", side + "Leg", {0, -40, 0});
    r.Add(side + "ToeBase", side + "Foot", {0, -6, 12});
    r.Add(side + "Toe_End", side + "ToeBase", {0, 0, 6});
    r.End(side + "Toe_End", {0, 0, 0});
  }
  r.Add("Spine", "Hips", {0, 6, 0});
  r.Add("Spine1", "Spine", {0, 8, 0});
  r.Add("Spine2", "Spine1", {0, 8, 0});
  r.Add("Spine3", "Spine2", {0, 8, 0});
  r.Add("Neck", "Spine3", {0, 10, 1});
  r.Add("Head", "Neck", {0, 9, 1});
  r.End("Head", {0, 0, 0});
  for (const double s : {1.0, -1.0}) {
    const std::string side = s > 0 ? "Left" : "Right";
    r.Add(side + "Shoulder", "Spine3", {s * 3, 6, 0});
    r.Add(side + "Arm", side + "Shoulder", {s * 10, 0, 0});
    r.Add(side + "ForeArm", side + "Arm", {s * 26, 0, 0});
    r.Add(side + "Hand", side + "ForeArm", {s * 24, 0, 0});
    r.Add(side + "HandThumb1", side + "Hand", {s * 3, -1, 3});
    r.Add(side + "HandThumb2", side + "HandThumb1", {s * 3, 0, 0});
    r.End(side + "HandThumb2", {s * 3, 0, 0});
    r.Add(side + "HandIndex1", side + "Hand", {s * 9, 0, 1});
    r.Add(side + "HandIndex2", side + "HandIndex1", {s * 3, 0, 0});
    r.End(side + "HandIndex2", {s * 3, 0, 0});
  }
  return r;
}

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
