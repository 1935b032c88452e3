#include "tests/support/bvh_rig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <sstream>
#include <utility>

#include "absl/status/statusor.h"

namespace toonstyle::testing {
namespace {

// A Y-up vector as the file writes it.
std::string Vec(const Eigen::Vector3d& v, bool z_up) {
  std::ostringstream s;
  s << v.x() << " " << (z_up ? -v.z() : v.y()) << " " << (z_up ? v.y() : v.z());
  return s.str();
}

}  // namespace

int Rig::Add(std::string name, const std::string& parent, Eigen::Vector3d offset, bool end_site) {
  nodes_.push_back({std::move(name), parent.empty() ? -1 : Index(parent), offset, end_site});
  return static_cast<int>(nodes_.size()) - 1;
}

void Rig::End(const std::string& parent, Eigen::Vector3d offset) {
  Add(parent + "_End", parent, offset, /*end_site=*/true);
}

void Rig::SetOffset(const std::string& name, Eigen::Vector3d offset) {
  nodes_[Index(name)].offset = offset;
}

void Rig::Remove(const std::string& name) {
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

bool Rig::Has(const std::string& name) const {
  for (const Node& n : nodes_) {
    if (n.name == name) return true;
  }
  return false;
}

Eigen::Vector3d Rig::Offset(const std::string& name) const { return nodes_[Index(name)].offset; }

Eigen::Vector3d Rig::RestPosition(const std::string& name) const {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = Index(name); nodes_[i].parent >= 0; i = nodes_[i].parent) {
    p += nodes_[i].offset;
  }
  return p;
}

std::string Rig::Parent(const std::string& name) const {
  const int p = nodes_[Index(name)].parent;
  return p < 0 ? "" : nodes_[p].name;
}

std::vector<std::string> Rig::Children(const std::string& name) const {
  const int i = Index(name);
  std::vector<std::string> out;
  for (const Node& n : nodes_) {
    if (n.parent == i) out.push_back(n.name);
  }
  return out;
}

std::vector<std::string> Rig::JointNames() const {
  std::vector<int> order;
  if (!nodes_.empty()) Order(0, &order);
  std::vector<std::string> names;
  for (int i : order) {
    if (!nodes_[i].end_site) names.push_back(nodes_[i].name);
  }
  return names;
}

RigPose Rig::DefaultPose(int frame) const {
  const double f = frame;
  RigPose pose;
  pose.root = Eigen::Vector3d(0.4 * f, 17.0 + 0.2 * std::sin(f), 0.3 * f);
  const std::vector<std::string> joints = JointNames();
  for (size_t k = 0; k < joints.size(); ++k) {
    const double j = static_cast<double>(k);
    const double amp = k == 0 ? 5.0 : 12.0;
    pose.rotations[joints[k]] = {amp * std::sin(0.7 * f + 1.3 * j),
                                 amp * std::sin(0.5 * f + 0.7 * j + 1.0),
                                 amp * std::sin(0.6 * f + 0.4 * j + 2.0)};
  }
  return pose;
}

std::string Rig::Text(const BvhWriteOptions& options) const {
  std::ostringstream out;
  out << "HIERARCHY\n";
  if (!nodes_.empty()) Write(0, 0, options.z_up, out);
  const std::vector<std::string> joints = JointNames();
  out << "MOTION\nFrames: " << options.frames << "\nFrame Time: ";
  // Enough digits that 1 / frame_time gives the frame rate back.
  out.precision(10);
  out << options.frame_time << "\n";
  out.precision(6);
  for (int f = 0; f < options.frames; ++f) {
    const RigPose pose =
        options.motion ? options.motion(f, f * options.frame_time) : DefaultPose(f);
    for (const auto& [name, rotation] : pose.rotations) {
      if (!Has(name))
        ADD_FAILURE() << "motion turns joint " << name << ", which the rig does not have";
    }
    out << Vec(pose.root, options.z_up);
    for (const std::string& name : joints) {
      const auto it = pose.rotations.find(name);
      const Eigen::Vector3d zyx = it == pose.rotations.end() ? Eigen::Vector3d::Zero() : it->second;
      // Y-up Rz(a) Ry(b) Rx(c) is Z-up Ry(-a) Rz(b) Rx(c) (header comment).
      out << " " << (options.z_up ? -zyx[0] : zyx[0]) << " " << zyx[1] << " " << zyx[2];
    }
    out << "\n";
  }
  return out.str();
}

std::string Rig::Text(bool z_up) const {
  BvhWriteOptions options;
  options.z_up = z_up;
  return Text(options);
}

io::BvhClip Rig::Clip(const BvhWriteOptions& options) const {
  absl::StatusOr<io::BvhClip> clip = io::ParseBvh(Text(options), "rig");
  EXPECT_TRUE(clip.ok()) << clip.status();
  return clip.ok() ? *std::move(clip) : io::BvhClip{};
}

io::BvhClip Rig::Clip(bool z_up) const {
  BvhWriteOptions options;
  options.z_up = z_up;
  return Clip(options);
}

int Rig::Index(const std::string& name) const {
  for (size_t i = 0; i < nodes_.size(); ++i) {
    if (nodes_[i].name == name) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no joint " << name;
  return 0;
}

void Rig::Order(int i, std::vector<int>* out) const {
  out->push_back(i);
  for (size_t c = 0; c < nodes_.size(); ++c) {
    if (nodes_[c].parent == i) Order(static_cast<int>(c), out);
  }
}

void Rig::Write(int i, int depth, bool z_up, std::ostream& out) const {
  const std::string pad(depth, ' ');
  const Node& n = nodes_[i];
  out << pad << (n.end_site ? "End Site" : (i == 0 ? "ROOT " : "JOINT ") + n.name) << "\n"
      << pad << "{\n"
      << pad << " OFFSET " << Vec(n.offset, z_up) << "\n";
  if (!n.end_site) {
    const char* rot = z_up ? "Yrotation Zrotation Xrotation" : "Zrotation Yrotation Xrotation";
    out << pad << " CHANNELS " << (i == 0 ? "6 Xposition Yposition Zposition " : "3 ") << rot
        << "\n";
  }
  for (size_t c = 0; c < nodes_.size(); ++c) {
    if (nodes_[c].parent == i) Write(static_cast<int>(c), depth + 1, z_up, out);
  }
  out << pad << "}\n";
}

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

}  // namespace toonstyle::testing
