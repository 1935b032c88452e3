// BVH motion capture files: parser and forward kinematics.
//
// Conventions (see core/io/README.md):
// - A joint's local transform is T * R. R is the product of its rotation
//   channels in the order the CHANNELS line lists them ("Zrotation Xrotation
//   Yrotation" gives R = Rz * Rx * Ry), angles in degrees, right-handed.
// - T is the OFFSET, except that each position channel a joint has (on ANY
//   joint, not only the root) replaces the matching OFFSET component for
//   that frame. Bandai-1 files carry 6 channels on every joint whose
//   position values equal the offsets (the root's OFFSET differs; its
//   channel values are the ones that count).
// - End Sites are leaf points without channels, named "<parent>_End" (a
//   number is appended if a parent has several).
// - World positions are in the file's unit; Y is up in most files (the
//   importer in bvh_import.h can also handle Z-up rigs).
//
// Thread-safety: the parser and ForwardKinematics are pure functions over
// their arguments; BvhClip is a plain value type.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace toonstyle::io {

enum class BvhChannel : int {
  kXposition = 0, kYposition, kZposition, kXrotation, kYrotation, kZrotation
};

// Hard limits that reject absurd (corrupt or hostile) files before any
// allocation proportional to the declared size.
inline constexpr int kMaxBvhJoints = 1000;         // joints incl. end sites
inline constexpr int kMaxBvhFrames = 10'000'000;   // declared "Frames:"
inline constexpr long long kMaxBvhValues = 500'000'000;  // frames x channels
// Largest |number| of an OFFSET or a motion channel (cm, mm or degrees):
// beyond it the value is corrupt, and forward kinematics would overflow
// (1e308 + 1e308 is inf, inf - inf NaN).
inline constexpr double kMaxBvhValue = 1e7;

struct BvhSkeleton {
  // One entry per joint incl. end sites, in file order: parents precede
  // children. parents[j] is -1 for a ROOT.
  std::vector<std::string> names;
  std::vector<int> parents;
  std::vector<Eigen::Vector3d> offsets;
  std::vector<std::vector<BvhChannel>> channels;  // empty for end sites
  std::vector<int> first_channel;  // column of channels[j][0] in a motion row
  std::vector<bool> is_end_site;
  int num_channels = 0;  // total over all joints (columns of a motion row)

  int num_joints() const { return static_cast<int>(names.size()); }
  // Index of the joint with exactly this name, or nullopt.
  std::optional<int> Find(std::string_view name) const;
};

struct BvhMotion {
  double frame_time = 0.0;  // seconds per frame, > 0
  Eigen::MatrixXd values;   // #frames by num_channels, angles in degrees
  int num_frames() const { return static_cast<int>(values.rows()); }
};

struct BvhClip {
  std::string name;  // file stem (or the name given for messages)
  BvhSkeleton skeleton;
  BvhMotion motion;
};

// Parses a whole BVH text. `file_name_for_messages` prefixes every error
// ("walk.bvh:12: ..."); errors name the line and, in MOTION, the frame.
absl::StatusOr<BvhClip> ParseBvh(std::string_view text,
                                 std::string_view file_name_for_messages);

// Reads and parses a .bvh file; clip.name is the file's stem.
absl::StatusOr<BvhClip> ReadBvhFile(const std::string& path);

// World positions of every joint (incl. end sites) in frame `frame`:
// 3 by #joints, column j = joint j. `frame` must be in [0, #frames); pass
// -1 for the rest pose (OFFSETs only, no rotation).
Eigen::Matrix3Xd ForwardKinematics(const BvhClip& clip, int frame);

// Name of a channel as written in files, e.g. "Zrotation".
std::string_view BvhChannelName(BvhChannel c);

}  // namespace toonstyle::io
