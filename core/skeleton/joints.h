// The 17 key points of a posture (nnsf.md section 1), one order everywhere.
//
// Order (Human3.6M style): pelvis, r_hip, r_knee, r_ankle, l_hip, l_knee,
// l_ankle, spine, thorax, neck, head, l_shoulder, l_elbow, l_wrist,
// r_shoulder, r_elbow, r_wrist. A posture is X = [x^1, y^1, ..., x^17, y^17]
// (d = 34). Pelvis is the root; bone b (b = 1..16) joins joint b to its parent.
//
// Thread-safety: constant data and pure functions; safe from any thread.
#pragma once

#include <array>
#include <optional>
#include <string_view>

namespace toonstyle {

inline constexpr int kNumJoints = 17;
inline constexpr int kFeatureDim = 2 * kNumJoints;  // d = 34
inline constexpr int kNumBones = kNumJoints - 1;    // one per non-root joint

enum class Joint : int {
  kPelvis = 0, kRHip, kRKnee, kRAnkle, kLHip, kLKnee, kLAnkle, kSpine,
  kThorax, kNeck, kHead, kLShoulder, kLElbow, kLWrist, kRShoulder, kRElbow,
  kRWrist,
};

inline constexpr std::array<std::string_view, kNumJoints> kJointNames = {
    "pelvis", "r_hip",  "r_knee",     "r_ankle",  "l_hip",   "l_knee",
    "l_ankle", "spine", "thorax",     "neck",     "head",    "l_shoulder",
    "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist"};

// Parent of each joint; -1 for the root (pelvis). Parents precede children.
inline constexpr std::array<int, kNumJoints> kJointParents = {
    -1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 9, 8, 11, 12, 8, 14, 15};

constexpr int Index(Joint j) { return static_cast<int>(j); }

// Index of a joint by its name in kJointNames, or nullopt.
inline std::optional<int> JointIndex(std::string_view name) {
  for (int i = 0; i < kNumJoints; ++i) {
    if (kJointNames[i] == name) return i;
  }
  return std::nullopt;
}

}  // namespace toonstyle
