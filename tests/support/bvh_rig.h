// BVH rigs the tests write themselves: a skeleton (joints, parents, rest
// offsets) plus a motion the caller supplies, written out as BVH text.
//
//   Rig rig = CmuRig();
//   BvhWriteOptions w;
//   w.frames = 240;
//   w.frame_time = 1.0 / 60;
//   w.motion = [](int frame, double seconds) {
//     RigPose pose;
//     pose.root = {0, 17, 10 * seconds};
//     pose.rotations["LeftUpLeg"] = {0, 0, -20 * std::sin(6 * seconds)};
//     return pose;
//   };
//   std::string text = rig.Text(w);
//
// The motion is always given Y-up (the BVH convention). z_up writes the same
// motion Z-up: every vector through (x, y, z) -> (x, -z, y) and every
// rotation conjugated, Rz(a) Ry(b) Rx(c) -> Ry(-a) Rz(b) Rx(c), so importing
// it with the Z-up correction gives the Y-up file's sequence.
//
// Thread-safety: Rig is a plain value; const members may be called from
// several threads. The motion callback is called from the calling thread.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/io/bvh.h"

namespace toonstyle::testing {

// One frame of motion, Y-up, in the rig's unit.
struct RigPose {
  Eigen::Vector3d root = Eigen::Vector3d::Zero();  // root joint position
  // Joint name -> local rotation (Z, Y, X) in degrees, applied as
  // Rz * Ry * Rx (the BVH channel order "Zrotation Yrotation Xrotation");
  // joints absent from the map do not turn. Names that are not joints of
  // the rig are an error (ADD_FAILURE) when the text is written.
  std::map<std::string, Eigen::Vector3d> rotations;
};

// frame in [0, frames); seconds = frame * frame_time.
using RigMotion = std::function<RigPose(int frame, double seconds)>;

struct BvhWriteOptions {
  int frames = 8;                  // MOTION rows
  double frame_time = 0.00833333;  // seconds per frame (120 fps)
  bool z_up = false;               // write Z-up (see header comment)
  // Empty: the rig's default motion (DefaultPose: every joint turning by up
  // to 12 degrees, the root walking).
  RigMotion motion;
};

// A skeleton written out as BVH text: joints in file order, parents first.
// End Sites are named "<parent>_End" as the parser names them.
class Rig {
 public:
  // Adds a joint (or End Site) below `parent` ("" for the root). Returns its
  // index in the rig.
  int Add(std::string name, const std::string& parent, Eigen::Vector3d offset,
          bool end_site = false);
  void End(const std::string& parent, Eigen::Vector3d offset);
  void SetOffset(const std::string& name, Eigen::Vector3d offset);
  // Splices a joint out: its children hang from its parent, their offsets
  // extended by its own.
  void Remove(const std::string& name);

  bool Has(const std::string& name) const;
  // The rest offset of a joint from its parent (ADD_FAILURE if absent).
  Eigen::Vector3d Offset(const std::string& name) const;
  // Rest position relative to the root joint (the offsets summed).
  Eigen::Vector3d RestPosition(const std::string& name) const;
  // The parent joint's name ("" for the root).
  std::string Parent(const std::string& name) const;
  // Child joints and End Sites in file order.
  std::vector<std::string> Children(const std::string& name) const;
  // Joints with channels (no End Sites) in the order of the MOTION columns.
  std::vector<std::string> JointNames() const;

  // The default motion's frame: joint k of JointNames() turning by
  // amp sin(...) with amp 5 degrees for the root and 12 for the others, the
  // root walking along (0.4, 0, 0.3) per frame at height 17.
  RigPose DefaultPose(int frame) const;

  // BVH text of the motion in `options`.
  std::string Text(const BvhWriteOptions& options) const;
  // BVH text of 8 frames of the default motion at 120 fps.
  std::string Text(bool z_up = false) const;

  // The text parsed back (ADD_FAILURE and an empty clip on a parse error).
  io::BvhClip Clip(const BvhWriteOptions& options) const;
  io::BvhClip Clip(bool z_up = false) const;

 private:
  struct Node {
    std::string name;
    int parent;
    Eigen::Vector3d offset;
    bool end_site;
  };
  int Index(const std::string& name) const;
  // Joint indices in file (depth-first) order.
  void Order(int i, std::vector<int>* out) const;
  void Write(int i, int depth, bool z_up, std::ostream& out) const;

  std::vector<Node> nodes_;
};

// The CMU skeleton as the cgspeed BVH conversions write it (offsets rounded
// from those files, inches-like unit, body height ~27): several joints
// coincide (zero-length LHipJoint, LowerBack, Neck and LeftShoulder
// connectors), with finger and toe joints. Its thighs splay outward by ~20
// degrees in the rest pose.
Rig CmuRig();

// A Mixamo-like rig (cm, body height ~150) with four spine joints,
// thumb/index fingers and toe joints; the head's End Site coincides with
// the head.
Rig FourSpineRig();

}  // namespace toonstyle::testing
