// BVH -> 17 key points: name rules, skeleton-structure rules, projection.
//
// Names only find the ends of the chains (hands/wrists, feet/ankles, head,
// neck); the rest follows from the hierarchy, which is what keeps the rules
// generic across rigs: elbow = the hand's nearest ancestor at a different
// position, shoulder = the elbow's (so CMU "LeftShoulder" and Mixamo
// "LeftArm" are both the upper arm, never the clavicle), likewise knee and
// hip from the ankle; pelvis = the lowest common ancestor of the hips
// (the joint the legs hang from), thorax = that of the shoulders (the joint
// the clavicles hang from).
//
// Many rigs carry zero-length connectors (CMU: LHipJoint, LowerBack, Neck,
// LeftShoulder), so a named joint can sit where another key point already
// is. No key point may coincide with its parent key point in kJointParents
// (a zero-length bone breaks every later length estimate): the neck moves
// down toward the head to the first joint at a new position (CMU Neck ->
// Neck1), head/neck/spine fall back to midpoints, and whatever still
// coincides is an error naming the key point (CheckBones).
#include "core/io/bvh_import.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "absl/status/status.h"
#include "core/io/str_util.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

namespace toonstyle::io {
using internal::Cat;

namespace {

enum class Side { kNone, kLeft, kRight };

std::string Normalize(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    }
  }
  return out;
}

// Limb words a bare "l"/"r" may be glued to (CMU "LHipJoint", "rhand").
bool IsLimbWord(std::string_view w) {
  static const std::set<std::string_view> kWords = {
      "hand", "wrist", "foot", "ankle", "toe", "toebase", "hip", "hipjoint",
      "knee", "elbow", "shoulder", "arm", "forearm", "upperarm", "lowerarm",
      "leg", "upleg", "upperleg", "lowerleg", "thigh", "shin", "calf",
      "collar", "clavicle", "fingers", "finger", "thumb", "heel"};
  while (!w.empty() && std::isdigit(static_cast<unsigned char>(w.back()))) {
    w.remove_suffix(1);
  }
  return kWords.count(w) > 0;
}

// Splits a joint name into its side and the normalized rest.
std::pair<Side, std::string> SideAndBase(std::string_view name) {
  const std::string n = Normalize(name);
  for (auto [word, side] : {std::pair{"left", Side::kLeft},
                            std::pair{"right", Side::kRight}}) {
    const std::string_view w(word);
    if (n.size() > w.size() && n.compare(0, w.size(), w) == 0) {
      return {side, n.substr(w.size())};
    }
    if (n.size() > w.size() && n.compare(n.size() - w.size(), w.size(), w) == 0) {
      return {side, n.substr(0, n.size() - w.size())};
    }
  }
  // A single-letter token between separators: "Hand_L", "l_hand", "foot.R".
  std::vector<std::string> tokens = absl::StrSplit(
      std::string(name), absl::ByAnyChar("_-. :|"), absl::SkipEmpty());
  auto letter = [](const std::string& t) {
    if (t == "L" || t == "l") return Side::kLeft;
    if (t == "R" || t == "r") return Side::kRight;
    return Side::kNone;
  };
  if (tokens.size() >= 2) {
    if (Side s = letter(tokens.back()); s != Side::kNone) {
      tokens.pop_back();
      return {s, Normalize(absl::StrJoin(tokens, ""))};
    }
    if (Side s = letter(tokens.front()); s != Side::kNone) {
      tokens.erase(tokens.begin());
      return {s, Normalize(absl::StrJoin(tokens, ""))};
    }
  }
  // Glued letter, only before/after a limb word ("lowerback" stays central).
  if (n.size() > 1 && (n.front() == 'l' || n.front() == 'r') &&
      IsLimbWord(std::string_view(n).substr(1))) {
    return {n.front() == 'l' ? Side::kLeft : Side::kRight, n.substr(1)};
  }
  if (n.size() > 1 && (n.back() == 'l' || n.back() == 'r') &&
      IsLimbWord(std::string_view(n).substr(0, n.size() - 1))) {
    return {n.back() == 'l' ? Side::kLeft : Side::kRight,
            n.substr(0, n.size() - 1)};
  }
  return {Side::kNone, n};
}

int Depth(const BvhSkeleton& sk, int j) {
  int d = 0;
  for (; sk.parents[j] >= 0; j = sk.parents[j]) ++d;
  return d;
}

bool IsAncestor(const BvhSkeleton& sk, int anc, int j) {
  for (j = sk.parents[j]; j >= 0; j = sk.parents[j]) {
    if (j == anc) return true;
  }
  return false;
}

// Two joints coincide when closer than this fraction of the frame-0
// bounding-box diagonal (0.2 mm on a 2 m box; far below any real bone).
constexpr double kCoincideFraction = 1e-4;

Eigen::Vector3d At(const Eigen::Matrix3Xd& pose, const KeyPointSource& s) {
  return s.b < 0 ? Eigen::Vector3d(pose.col(s.a))
                 : Eigen::Vector3d(0.5 * (pose.col(s.a) + pose.col(s.b)));
}

class Mapper {
 public:
  Mapper(const BvhClip& clip, const std::map<std::string, std::string>& map,
         std::vector<std::string>* warnings)
      : clip_(clip), sk_(clip.skeleton), overrides_(map), warnings_(warnings) {
    pose_ = ForwardKinematics(clip, clip.motion.num_frames() > 0 ? 0 : -1);
    const double diag = pose_.cols() > 0
        ? (pose_.rowwise().maxCoeff() - pose_.rowwise().minCoeff()).norm()
        : 1.0;
    eps_ = kCoincideFraction * std::max(diag, 1e-9);
  }

  absl::StatusOr<std::vector<KeyPointSource>> Run() {
    for (const auto& [kp, joint] : overrides_) {
      if (!JointIndex(kp)) {
        return absl::InvalidArgumentError(Cat(
            clip_.name, ": joint_map key '", kp, "' is not a key point"));
      }
      if (!sk_.Find(joint)) {
        return absl::InvalidArgumentError(
            Cat(clip_.name, ": joint_map['", kp, "'] = '", joint,
                         "' is not a joint of the BVH"));
      }
    }
    out_.assign(kNumJoints, {});
    for (Side side : {Side::kLeft, Side::kRight}) {
      const bool l = side == Side::kLeft;
      if (absl::Status s = Chain(side, {"hand", "wrist"},
                                 l ? Joint::kLWrist : Joint::kRWrist,
                                 l ? Joint::kLElbow : Joint::kRElbow,
                                 l ? Joint::kLShoulder : Joint::kRShoulder);
          !s.ok()) {
        return s;
      }
      if (absl::Status s = Chain(side, {"foot", "ankle"},
                                 l ? Joint::kLAnkle : Joint::kRAnkle,
                                 l ? Joint::kLKnee : Joint::kRKnee,
                                 l ? Joint::kLHip : Joint::kRHip);
          !s.ok()) {
        return s;
      }
    }
    if (absl::Status s = Common(Joint::kPelvis, Joint::kLHip, Joint::kRHip);
        !s.ok()) {
      return s;
    }
    if (absl::Status s =
            Common(Joint::kThorax, Joint::kLShoulder, Joint::kRShoulder);
        !s.ok()) {
      return s;
    }
    if (absl::Status s = Head(); !s.ok()) return s;
    Neck();
    if (absl::Status s = Spine(); !s.ok()) return s;
    if (absl::Status s = CheckBones(); !s.ok()) return s;
    return out_;
  }

 private:
  bool Override(Joint kp) {
    auto it = overrides_.find(std::string(kJointNames[Index(kp)]));
    if (it == overrides_.end()) return false;
    Set(kp, *sk_.Find(it->second));
    out_[Index(kp)].description += " (joint_map)";
    return true;
  }
  void Set(Joint kp, int j) { out_[Index(kp)] = {j, -1, sk_.names[j]}; }
  int Get(Joint kp) const { return out_[Index(kp)].a; }
  // Positions are frame 0's (the rest pose if there is no frame): for
  // rotation-only rigs both agree, and rigs with position channels on every
  // joint (Bandai-1) are only right in a real frame.
  bool Same(int a, int b) const {
    return (pose_.col(a) - pose_.col(b)).norm() <= eps_;
  }
  bool SameKp(Joint a, Joint b) const {
    return (At(pose_, out_[Index(a)]) - At(pose_, out_[Index(b)])).norm() <=
           eps_;
  }
  std::string_view Name(Joint kp) const { return kJointNames[Index(kp)]; }
  const std::string& Desc(Joint kp) const {
    return out_[Index(kp)].description;
  }
  void SetMidpoint(Joint kp, Joint a, Joint b) {
    out_[Index(kp)] = {Get(a), Get(b),
                       Cat("midpoint(", Name(a), ", ", Name(b), ")")};
  }
  // Nearest ancestor of j at a different position (skips zero-length
  // connector joints such as CMU's LHipJoint), or -1.
  int DistinctAncestor(int j) const {
    for (int p = sk_.parents[j]; p >= 0; p = sk_.parents[p]) {
      if (!Same(p, j)) return p;
    }
    return -1;
  }
  absl::Status NotFound(Joint kp, std::string_view why) const {
    return absl::NotFoundError(Cat(
        clip_.name, ": cannot place key point '", Name(kp), "': ", why,
        "; set joint_map[\"", Name(kp), "\"]"));
  }
  absl::Status Coincides(Joint kp, Joint other) const {
    return NotFound(kp, Cat("'", Desc(kp), "' is at the position of ",
                            Name(other), " '", Desc(other),
                            "' on frame 0 (a zero-length bone)"));
  }

  // The shallowest non-end-site joint on `side` whose base name is one of
  // `words`.
  int FindNamed(Side side, std::initializer_list<std::string_view> words) {
    int best = -1;
    for (int j = 0; j < sk_.num_joints(); ++j) {
      if (sk_.is_end_site[j]) continue;
      auto [s, base] = SideAndBase(sk_.names[j]);
      if (s != side) continue;
      if (std::find(words.begin(), words.end(), base) == words.end()) continue;
      if (best < 0 || Depth(sk_, j) < Depth(sk_, best)) best = j;
    }
    return best;
  }

  absl::Status Chain(Side side, std::initializer_list<std::string_view> end,
                     Joint tip, Joint mid, Joint top) {
    if (!Override(tip)) {
      const int j = FindNamed(side, end);
      if (j < 0) {
        return NotFound(tip, Cat("no joint named like ",
                                          side == Side::kLeft ? "left " : "right ",
                                          *end.begin(), " or ", *(end.end() - 1)));
      }
      Set(tip, j);
    }
    for (auto [child, kp] : {std::pair{tip, mid}, std::pair{mid, top}}) {
      if (Override(kp)) continue;
      const int p = DistinctAncestor(Get(child));
      if (p < 0) return NotFound(kp, "the chain ends at the root");
      Set(kp, p);
    }
    return absl::OkStatus();
  }

  // kp = lowest common ancestor of a and b.
  absl::Status Common(Joint kp, Joint a, Joint b) {
    if (Override(kp)) return absl::OkStatus();
    for (int p = Get(a); p >= 0; p = sk_.parents[p]) {
      if (p != Get(a) && (p == Get(b) || IsAncestor(sk_, p, Get(b)))) {
        Set(kp, p);
        return absl::OkStatus();
      }
    }
    return NotFound(kp, Cat("'", kJointNames[Index(a)], "' and '",
                                     kJointNames[Index(b)],
                                     "' share no ancestor"));
  }

  // head = the joint named head, moved to its End Site when that has a
  // non-zero offset (top of the head); it must not sit on the thorax.
  absl::Status Head() {
    if (!Override(Joint::kHead)) {
      const int head = FindNamed(Side::kNone, {"head"});
      if (head < 0) return NotFound(Joint::kHead, "no joint named 'head'");
      named_head_ = head;
      Set(Joint::kHead, head);
      for (int j = head + 1; j < sk_.num_joints(); ++j) {
        if (sk_.parents[j] == head && sk_.is_end_site[j] && !Same(j, head)) {
          Set(Joint::kHead, j);  // top of the head
          break;
        }
      }
    }
    if (SameKp(Joint::kHead, Joint::kThorax)) {
      return Coincides(Joint::kHead, Joint::kThorax);
    }
    return absl::OkStatus();
  }

  // neck = the joint named neck, or, if that coincides with the thorax or
  // the head, the first joint below it toward the head (above the joint
  // named head) at a position distinct from both (CMU Neck -> Neck1); else
  // midpoint(thorax, head). Head and thorax are distinct (Head()), so the
  // midpoint is too.
  void Neck() {
    if (Override(Joint::kNeck)) return;
    const int thorax = Get(Joint::kThorax), head = Get(Joint::kHead);
    const int neck = FindNamed(Side::kNone, {"neck"});
    if (neck < 0) {
      SetMidpoint(Joint::kNeck, Joint::kThorax, Joint::kHead);
      warnings_->push_back(Cat(
          clip_.name, ": no 'neck' joint; neck = midpoint(thorax, head)"));
      return;
    }
    // Joints from the neck down to (not including) the head key point.
    std::vector<int> path;
    for (int p = sk_.parents[head]; p >= 0; p = sk_.parents[p]) {
      path.push_back(p);
      if (p == neck) break;
    }
    if (path.empty() || path.back() != neck) path = {neck};  // not above head
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
      const int j = *it;
      if (j == named_head_ || j == thorax || IsAncestor(sk_, j, thorax) ||
          Same(j, thorax) || Same(j, head)) {
        continue;
      }
      Set(Joint::kNeck, j);
      return;
    }
    const std::string_view where =
        Same(neck, thorax) ? "at the thorax"
        : Same(neck, head) ? "at the head"
                           : "not between thorax and head";
    SetMidpoint(Joint::kNeck, Joint::kThorax, Joint::kHead);
    warnings_->push_back(Cat(
        clip_.name, ": joint '", sk_.names[neck], "' is ", where,
        " and no joint toward the head is elsewhere; neck = "
        "midpoint(thorax, head)"));
  }

  // spine = the joint strictly between pelvis and thorax closest to their
  // midpoint, at neither's position; else their midpoint.
  absl::Status Spine() {
    if (Override(Joint::kSpine)) return absl::OkStatus();
    if (SameKp(Joint::kThorax, Joint::kPelvis)) {
      return Coincides(Joint::kThorax, Joint::kPelvis);
    }
    const int pelvis = Get(Joint::kPelvis), thorax = Get(Joint::kThorax);
    const Eigen::Vector3d mid = 0.5 * (pose_.col(pelvis) + pose_.col(thorax));
    int best = -1;
    if (IsAncestor(sk_, pelvis, thorax)) {
      for (int p = sk_.parents[thorax]; p >= 0 && p != pelvis;
           p = sk_.parents[p]) {
        if (Same(p, pelvis) || Same(p, thorax)) continue;
        if (best < 0 || (pose_.col(p) - mid).norm() <
                            (pose_.col(best) - mid).norm()) {
          best = p;
        }
      }
    }
    if (best >= 0) {
      Set(Joint::kSpine, best);
    } else {
      SetMidpoint(Joint::kSpine, Joint::kPelvis, Joint::kThorax);
      warnings_->push_back(Cat(
          clip_.name,
          ": no joint between pelvis and thorax; spine = their midpoint"));
    }
    return absl::OkStatus();
  }

  // Every bone of the 17-point tree must have a length on frame 0; the
  // rules above guarantee it for their own choices, this catches the rest
  // (limbs hanging at the trunk joint, joint_map overrides).
  absl::Status CheckBones() const {
    for (int k = 1; k < kNumJoints; ++k) {
      const auto kp = static_cast<Joint>(k);
      const auto parent = static_cast<Joint>(kJointParents[k]);
      if (SameKp(kp, parent)) return Coincides(kp, parent);
    }
    return absl::OkStatus();
  }

  const BvhClip& clip_;
  const BvhSkeleton& sk_;
  const std::map<std::string, std::string>& overrides_;
  std::vector<std::string>* warnings_;
  Eigen::Matrix3Xd pose_;
  double eps_ = 0;
  int named_head_ = -1;  // the joint named head, -1 if head was overridden
  std::vector<KeyPointSource> out_;
};

// Z-up to Y-up as a proper rotation (x, y, z) -> (x, z, -y), so a Z-up
// character facing -Y ends up facing +Z.
Eigen::Vector3d ToYUp(const Eigen::Vector3d& p, bool z_up) {
  return z_up ? Eigen::Vector3d(p.x(), p.z(), -p.y()) : p;
}

double Deg2Rad(double d) { return d * M_PI / 180.0; }

}  // namespace

absl::StatusOr<std::vector<KeyPointSource>> MapBvhJoints(
    const BvhClip& clip, const std::map<std::string, std::string>& joint_map,
    std::vector<std::string>* warnings) {
  std::vector<std::string> ignored;
  return Mapper(clip, joint_map, warnings ? warnings : &ignored).Run();
}

namespace {
Eigen::Matrix3d CameraRotation(const OrthoCamera& camera, double extra_azimuth_deg) {
  return Eigen::AngleAxisd(Deg2Rad(camera.elevation_deg), Eigen::Vector3d::UnitX()).toRotationMatrix() *
         Eigen::AngleAxisd(Deg2Rad(camera.azimuth_deg + extra_azimuth_deg), Eigen::Vector3d::UnitY())
             .toRotationMatrix();
}
}  // namespace

double DepthOrtho(const OrthoCamera& camera, double extra_azimuth_deg, const Eigen::Vector3d& p) {
  return (CameraRotation(camera, extra_azimuth_deg) * p).z();
}

Eigen::Vector2d ProjectOrtho(const OrthoCamera& camera,
                             double extra_azimuth_deg,
                             const Eigen::Vector3d& p) {
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(Deg2Rad(camera.elevation_deg), Eigen::Vector3d::UnitX())
          .toRotationMatrix() *
      Eigen::AngleAxisd(Deg2Rad(camera.azimuth_deg + extra_azimuth_deg),
                        Eigen::Vector3d::UnitY())
          .toRotationMatrix();
  const Eigen::Vector3d q = r * p;
  return {q.x(), q.y()};
}

absl::StatusOr<BvhImport> ImportBvh(const BvhClip& clip,
                                    const BvhImportOptions& options) {
  BvhImport result;
  for (const auto& [field, deg] : {std::pair{"camera.azimuth_deg", options.camera.azimuth_deg},
                                   std::pair{"camera.elevation_deg", options.camera.elevation_deg}}) {
    if (!std::isfinite(deg) || std::abs(deg) > 360.0) {
      return absl::InvalidArgumentError(
          Cat(field, ": ", deg, " is not a finite angle in [-360, 360] degrees"));
    }
  }
  absl::StatusOr<std::vector<KeyPointSource>> sources =
      MapBvhJoints(clip, options.joint_map, &result.warnings);
  if (!sources.ok()) return sources.status();
  for (int k = 0; k < kNumJoints; ++k) {
    result.mapping[std::string(kJointNames[k])] = (*sources)[k].description;
  }
  auto src = [&](Joint j) -> const KeyPointSource& {
    return (*sources)[Index(j)];
  };
  const int frames = clip.motion.num_frames();
  const Eigen::Matrix3Xd first = ForwardKinematics(clip, frames > 0 ? 0 : -1);

  bool z_up = options.up_axis == UpAxis::kZ;
  if (options.up_axis == UpAxis::kAuto) {
    const Eigen::Vector3d up = At(first, src(Joint::kHead)) -
                               At(first, src(Joint::kPelvis));
    z_up = std::abs(up.z()) > std::abs(up.y());
    if (z_up) {
      result.warnings.push_back(Cat(
          clip.name, ": up axis detected as Z; rotated to Y-up"));
    }
  }
  double extra_azimuth = 0.0;
  if (options.camera.relative_to_facing) {
    auto y = [&](Joint j) { return ToYUp(At(first, src(j)), z_up); };
    const Eigen::Vector3d left = (y(Joint::kLHip) - y(Joint::kRHip)) +
                                 (y(Joint::kLShoulder) - y(Joint::kRShoulder));
    // forward = left x up; its heading angle is turned to 0 (+Z).
    const Eigen::Vector3d forward(-left.z(), 0.0, left.x());
    if (forward.norm() > 0) {
      extra_azimuth = -std::atan2(forward.x(), forward.z()) * 180.0 / M_PI;
    }
  }

  SkeletonSequence& seq = result.sequence;
  seq.character = options.character;
  seq.motion_class = options.motion_class;
  seq.fps = 1.0 / clip.motion.frame_time;
  seq.space = CoordinateSpace::kWorld;
  seq.unit = options.unit;
  seq.points.resize(frames, kFeatureDim);
  seq.confidence = Eigen::MatrixXd::Ones(frames, kNumJoints);
  result.depth.resize(frames, kNumJoints);
  for (int f = 0; f < frames; ++f) {
    const Eigen::Matrix3Xd pose = ForwardKinematics(clip, f);
    for (int k = 0; k < kNumJoints; ++k) {
      const Eigen::Vector3d p = ToYUp(At(pose, (*sources)[k]), z_up);
      const Eigen::Vector2d xy = ProjectOrtho(options.camera, extra_azimuth, p);
      if (!xy.allFinite()) {
        // A present point is finite (ValidateSequence): say where it broke.
        return absl::InvalidArgumentError(
            Cat(clip.name, ": frame ", f, ": key point ", kJointNames[k], " (",
                (*sources)[k].description, ") is not finite after forward kinematics and ",
                "projection; a channel value or the camera angle is out of range"));
      }
      seq.set(f, k, xy);
      result.depth(f, k) = DepthOrtho(options.camera, extra_azimuth, p);
    }
  }
  return result;
}

absl::StatusOr<ClipLabels> ParseLabeledClipName(std::string_view stem) {
  std::vector<std::string> parts = absl::StrSplit(internal::Fix(stem), '_');
  const bool ok = parts.size() >= 4 &&
                  std::none_of(parts.begin(), parts.end(),
                               [](const std::string& p) { return p.empty(); });
  if (!ok) {
    return absl::InvalidArgumentError(
        Cat("clip name '", stem,
                     "' is not <prefix>_<content>_<style>_<take>"));
  }
  const size_t n = parts.size();
  ClipLabels labels;
  labels.take = std::string(parts[n - 1]);
  labels.style = std::string(parts[n - 2]);
  labels.content = std::string(parts[n - 3]);
  labels.prefix = absl::StrJoin(parts.begin(), parts.begin() + (n - 3), "_");
  return labels;
}

}  // namespace toonstyle::io
