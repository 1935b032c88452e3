#include "tests/support/bvh_dataset.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace toonstyle::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Rad(double deg) { return deg * kPi / 180.0; }

Eigen::Matrix3d Rx(double deg) {
  return Eigen::AngleAxisd(Rad(deg), Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d Ry(double deg) {
  return Eigen::AngleAxisd(Rad(deg), Eigen::Vector3d::UnitY()).toRotationMatrix();
}

// The rotation taking direction `from` to direction `to` by the shortest
// arc (the segment's rest direction to where the motion points it).
Eigen::Matrix3d Align(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
}

// (a, b, c) in degrees with r = Rz(a) Ry(b) Rx(c), continuous near identity.
Eigen::Vector3d ZyxDegrees(const Eigen::Matrix3d& r) {
  const double b = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double c = std::atan2(r(2, 1), r(2, 2));
  const double a = std::atan2(r(1, 0), r(0, 0));
  return Eigen::Vector3d(a, b, c) * 180.0 / kPi;
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// A limb side: segment lengths and rest directions from the rig's offsets.
struct Side {
  double sign = 1;  // +1 left (+X in the rest pose), -1 right
  std::string up_leg, leg, foot, arm, fore_arm;
  Eigen::Vector3d hip;           // the up-leg joint's rest position
  Eigen::Vector3d thigh, shank;  // rest offsets of leg and foot
  Eigen::Vector3d upper, fore;   // rest offsets of forearm and its child
};

// What the motion needs of the rig.
struct Body {
  std::vector<std::string> joints;  // file order
  std::map<std::string, std::string> parent;
  std::vector<std::string> spine;  // LowerBack, Spine*: the trunk's lean
  std::vector<std::string> head;   // Neck*, Head
  Side side[2];
  double foot_height = 0;  // ankle above the lowest rest point
};

absl::StatusOr<Body> DescribeRig(const Rig& rig) {
  Body body;
  if (!rig.Has("Hips"))
    return absl::InvalidArgumentError("synthetic motion: the rig has no joint 'Hips'");
  body.joints = rig.JointNames();
  if (body.joints.empty() || body.joints.front() != "Hips")
    return absl::InvalidArgumentError("synthetic motion: 'Hips' must be the root joint");
  double lowest = 0;
  for (const std::string& j : body.joints) {
    body.parent[j] = rig.Parent(j);
    for (const std::string& c : rig.Children(j)) lowest = std::min(lowest, rig.RestPosition(c).y());
    if (j == "LowerBack" || StartsWith(j, "Spine")) body.spine.push_back(j);
    if (StartsWith(j, "Neck") || j == "Head") body.head.push_back(j);
  }
  for (int i = 0; i < 2; ++i) {
    Side& s = body.side[i];
    s.sign = i == 0 ? 1.0 : -1.0;
    const std::string name = i == 0 ? "Left" : "Right";
    s.up_leg = name + "UpLeg";
    s.leg = name + "Leg";
    s.foot = name + "Foot";
    s.arm = name + "Arm";
    s.fore_arm = name + "ForeArm";
    for (const std::string* j : {&s.up_leg, &s.leg, &s.foot, &s.arm, &s.fore_arm}) {
      if (!rig.Has(*j) || rig.Children(*j).empty())
        return absl::InvalidArgumentError(
            absl::StrCat("synthetic motion: the rig has no joint '", *j, "' with a child"));
    }
    s.hip = rig.RestPosition(s.up_leg);
    s.thigh = rig.Offset(s.leg);
    s.shank = rig.Offset(s.foot);
    s.upper = rig.Offset(s.fore_arm);
    s.fore = rig.Offset(rig.Children(s.fore_arm).front());
    body.foot_height = std::max(body.foot_height, rig.RestPosition(s.foot).y() - lowest);
  }
  return body;
}

// One frame in the heading frame (facing +Z): the root position and the
// absolute rotations of the driven joints; the others turn with their parent.
struct Frame {
  Eigen::Vector3d root = Eigen::Vector3d::Zero();
  std::map<std::string, Eigen::Matrix3d> absolute;
};

// Trunk lean: every spine segment turned forward by lean_deg, the neck and
// head following by 40%; returns the thorax's rotation (the arms hang from
// it).
Eigen::Matrix3d Lean(const Body& body, double lean_deg, Frame* f) {
  for (const std::string& j : body.spine) f->absolute[j] = Rx(lean_deg);
  for (const std::string& j : body.head) f->absolute[j] = Rx(0.4 * lean_deg);
  return body.spine.empty() ? Eigen::Matrix3d::Identity() : Rx(lean_deg);
}

// An arm hanging from the thorax (rotation t), swung forward by `swing`
// degrees, the elbow bent forward by `bend`.
void HangingArm(const Side& s, const Eigen::Matrix3d& t, double swing, double bend, Frame* f) {
  const Eigen::Vector3d hang(s.sign * std::sin(Rad(8)), -std::cos(Rad(8)), 0);
  f->absolute[s.arm] = t * Rx(-swing) * Align(s.upper, hang);
  f->absolute[s.fore_arm] = t * Rx(-swing - bend) * Align(s.fore, hang);
}

// Both legs bent with planted feet: thighs flexed forward by h degrees,
// shanks tilted forward by g (knees ahead of the ankles), feet flat; the
// hips go down and back so the ankles stay where they stand.
void BentLegs(const Body& body, double h, double g, Frame* f) {
  double y = -INFINITY, z = 0;
  const Eigen::Vector3d down(0, -1, 0);
  for (const Side& s : body.side) {
    f->absolute[s.up_leg] = Rx(-h) * Align(s.thigh, down);
    f->absolute[s.leg] = Rx(g) * Align(s.shank, down);
    f->absolute[s.foot] = Eigen::Matrix3d::Identity();
    const double l1 = s.thigh.norm(), l2 = s.shank.norm();
    y = std::max(y, body.foot_height + l1 * std::cos(Rad(h)) + l2 * std::cos(Rad(g)) - s.hip.y());
    z -= 0.5 * (l1 * std::sin(Rad(h)) - l2 * std::sin(Rad(g)));
  }
  f->root = Eigen::Vector3d(0, y, z);
}

Frame Walk(const Body& body, const SyntheticStyle& style, double phi) {
  Frame f;
  constexpr double kStride = 22, kSwingKnee = 35;  // degrees
  const double theta = kStride * std::sin(phi);    // left thigh, forward > 0
  double y = -INFINITY;
  const Eigen::Vector3d down(0, -1, 0);
  for (const Side& s : body.side) {
    const double th = s.sign * theta;
    // The knee bends while the thigh swings forward (d theta / dt > 0).
    const double knee = kSwingKnee * std::max(0.0, s.sign * std::cos(phi));
    f.absolute[s.up_leg] = Rx(-th) * Align(s.thigh, down);
    f.absolute[s.leg] = Rx(-th + knee) * Align(s.shank, down);
    f.absolute[s.foot] = Eigen::Matrix3d::Identity();
    const double reach =
        s.thigh.norm() * std::cos(Rad(th)) + s.shank.norm() * std::cos(Rad(th - knee));
    y = std::max(y, body.foot_height + reach - s.hip.y());  // the lower ankle on the ground
  }
  f.root.y() = y;
  f.absolute["Hips"] = Ry(3 * std::sin(phi));
  const Eigen::Matrix3d t = Lean(body, style.lean_deg + 3, &f);
  const double swing = 18 * style.arm_scale * std::sin(phi);  // opposite to the legs
  for (const Side& s : body.side) {
    const double sw = -s.sign * swing;
    HangingArm(s, t, sw, 12 + 0.5 * std::max(0.0, sw), &f);
  }
  return f;
}

Frame Wave(const Body& body, const SyntheticStyle& style, double phi) {
  Frame f;
  const double knees = 5 + 2 * (1 - std::cos(phi / 2));  // a slow, slight bounce
  BentLegs(body, knees, 0.55 * knees, &f);
  const Eigen::Matrix3d t = Lean(body, style.lean_deg, &f);
  const Side& left = body.side[0];
  const Side& right = body.side[1];
  HangingArm(left, t, 4 * style.arm_scale * std::sin(phi / 2), 10, &f);
  const double r = right.sign;
  f.absolute[right.arm] =
      t * Align(right.upper, Eigen::Vector3d(r * std::cos(Rad(35)), std::sin(Rad(35)), 0.25));
  const double w =
      15 + std::min(45.0, 22 * style.arm_scale) * std::sin(phi);  // from vertical, outward
  f.absolute[right.fore_arm] =
      t * Align(right.fore, Eigen::Vector3d(r * std::sin(Rad(w)), std::cos(Rad(w)), 0.2));
  return f;
}

Frame Squat(const Body& body, const SyntheticStyle& style, double phi) {
  Frame f;
  const double h = 65 * 0.5 * (1 - std::cos(phi));
  BentLegs(body, h, 0.55 * h, &f);
  const Eigen::Matrix3d t = Lean(body, style.lean_deg + 0.45 * h, &f);
  for (const Side& s : body.side) HangingArm(s, t, (10 + 0.9 * h) * style.arm_scale, 10, &f);
  return f;
}

// The absolute rotations turned into local joint rotations (BVH channels).
RigPose ToLocal(const Body& body, const Frame& f, double heading_deg) {
  const Eigen::Matrix3d heading = Ry(heading_deg);
  std::map<std::string, Eigen::Matrix3d> world;
  RigPose pose;
  pose.root = heading * f.root;
  for (const std::string& j : body.joints) {
    const std::string& p = body.parent.at(j);
    const Eigen::Matrix3d parent = p.empty() ? Eigen::Matrix3d::Identity() : world.at(p);
    const auto it = f.absolute.find(j);
    world[j] = it != f.absolute.end() ? Eigen::Matrix3d(heading * it->second)
               : p.empty()            ? heading
                                      : parent;
    Eigen::Vector3d zyx = ZyxDegrees(parent.transpose() * world[j]);
    zyx = (zyx.array().abs() < 1e-9).select(0.0, zyx);  // no "-0" or 1e-15 in the file
    pose.rotations[j] = zyx;
  }
  return pose;
}

// Uniform in [lo, hi) from the generator's next 53 bits (portable, unlike
// std::uniform_real_distribution).
double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

absl::Status CheckLabel(const std::string& what, const std::string& label) {
  if (label.empty() || label.find_first_of("_/\\") != std::string::npos)
    return absl::InvalidArgumentError(absl::StrCat("synthetic dataset: ", what, " '", label,
                                                   "' must be non-empty without '_' or '/'"));
  return absl::OkStatus();
}

}  // namespace

std::vector<SyntheticStyle> BuiltInStyles() {
  return {{"normal", 2, 1.0, 1.0}, {"proud", -8, 1.3, 0.9},  {"tired", 15, 0.35, 0.7},
          {"happy", -2, 1.8, 1.3}, {"sneaky", 22, 0.6, 0.8}, {"angry", 8, 1.5, 1.2}};
}

std::vector<SyntheticStyle> BuiltInStyles(const std::vector<std::string>& names) {
  const std::vector<SyntheticStyle> all = BuiltInStyles();
  std::vector<SyntheticStyle> out;
  for (const std::string& n : names) {
    const auto it =
        std::find_if(all.begin(), all.end(), [&](const SyntheticStyle& s) { return s.name == n; });
    if (it == all.end()) {
      ADD_FAILURE() << "no built-in synthetic style '" << n << "'";
      continue;
    }
    out.push_back(*it);
  }
  return out;
}

absl::StatusOr<RigMotion> SyntheticMotion(const Rig& rig, const SyntheticClip& clip) {
  absl::StatusOr<Body> body = DescribeRig(rig);
  if (!body.ok()) return body.status();
  // Cycle frequency (Hz) at tempo 1 and the frame of one phase.
  double hz = 0;
  Frame (*pose)(const Body&, const SyntheticStyle&, double) = nullptr;
  if (clip.content == "walk") {
    hz = 0.9;
    pose = Walk;
  } else if (clip.content == "wave") {
    hz = 1.5;
    pose = Wave;
  } else if (clip.content == "squat") {
    hz = 0.5;
    pose = Squat;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("synthetic motion: unknown content '", clip.content, "' (walk, wave, squat)"));
  }
  const double omega = 2 * kPi * hz * clip.style.tempo;
  // Walking speed: the stance foot moves back by 2 L sin(stride) per half
  // cycle, L the mean leg length.
  double speed = 0;
  if (clip.content == "walk") {
    for (const Side& s : body->side) speed += 0.5 * (s.thigh.norm() + s.shank.norm());
    speed *= 2 * std::sin(Rad(22)) * omega / kPi;
  }
  return RigMotion([body = *std::move(body), clip, omega, speed, pose](int, double seconds) {
    Frame f = pose(body, clip.style, omega * seconds + clip.phase);
    f.root.z() += speed * seconds;
    return ToLocal(body, f, clip.heading_deg);
  });
}

absl::StatusOr<BvhWriteOptions> SyntheticClipOptions(const Rig& rig, const SyntheticClip& clip,
                                                     double fps, bool z_up) {
  if (!(fps > 0 && fps <= 1000))
    return absl::InvalidArgumentError(
        absl::StrCat("synthetic clip: fps ", fps, " outside (0, 1000]"));
  if (!(clip.seconds > 0))
    return absl::InvalidArgumentError(absl::StrCat("synthetic clip: length ", clip.seconds, " s"));
  absl::StatusOr<RigMotion> motion = SyntheticMotion(rig, clip);
  if (!motion.ok()) return motion.status();
  BvhWriteOptions options;
  options.frames = std::max(2, static_cast<int>(std::lround(clip.seconds * fps)));
  options.frame_time = 1.0 / fps;
  options.z_up = z_up;
  options.motion = *std::move(motion);
  return options;
}

SyntheticClip SyntheticTake(const SyntheticDataset& spec, int style, int content, int take) {
  std::seed_seq seq{static_cast<uint32_t>(spec.seed), static_cast<uint32_t>(spec.seed >> 32),
                    static_cast<uint32_t>(style), static_cast<uint32_t>(content),
                    static_cast<uint32_t>(take)};
  std::mt19937_64 rng(seq);
  SyntheticClip clip;
  clip.content = spec.contents[content];
  clip.style = spec.styles[style];
  clip.phase = Uniform(rng, 0, 2 * kPi);
  clip.heading_deg = Uniform(rng, -20, 20);
  clip.style.arm_scale *= Uniform(rng, 0.94, 1.06);
  clip.style.tempo *= Uniform(rng, 0.96, 1.04);
  clip.style.lean_deg += Uniform(rng, -2, 2);
  clip.seconds = std::clamp(spec.seconds + Uniform(rng, -0.5, 0.5), 2.0, 4.0);
  return clip;
}

absl::StatusOr<std::vector<std::string>> WriteSyntheticDataset(const std::string& dir,
                                                               const SyntheticDataset& spec) {
  namespace fs = std::filesystem;
  if (spec.prefix.empty() || spec.prefix.find('/') != std::string::npos ||
      spec.prefix.front() == '_' || spec.prefix.back() == '_' ||
      spec.prefix.find("__") != std::string::npos)
    return absl::InvalidArgumentError(
        absl::StrCat("synthetic dataset: bad prefix '", spec.prefix, "'"));
  for (const SyntheticStyle& s : spec.styles) {
    if (absl::Status st = CheckLabel("style", s.name); !st.ok()) return st;
  }
  for (const std::string& c : spec.contents) {
    if (absl::Status st = CheckLabel("content", c); !st.ok()) return st;
  }
  if (spec.takes < 1 || spec.takes > 999)
    return absl::InvalidArgumentError(
        absl::StrCat("synthetic dataset: ", spec.takes, " takes, need 1..999"));
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("creating '", dir, "': ", ec.message()));
  std::vector<std::string> paths;
  for (size_t s = 0; s < spec.styles.size(); ++s) {
    for (size_t c = 0; c < spec.contents.size(); ++c) {
      for (int t = 0; t < spec.takes; ++t) {
        const SyntheticClip clip = SyntheticTake(spec, static_cast<int>(s), static_cast<int>(c), t);
        absl::StatusOr<BvhWriteOptions> options =
            SyntheticClipOptions(spec.rig, clip, spec.fps, spec.z_up);
        if (!options.ok()) return options.status();
        const std::string path =
            (fs::path(dir) / absl::StrFormat("%s_%s_%s_%03d.bvh", spec.prefix, clip.content,
                                             clip.style.name, t + 1))
                .string();
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out << spec.rig.Text(*options);
        out.close();
        if (!out) return absl::UnavailableError(absl::StrCat("writing '", path, "' failed"));
        paths.push_back(path);
      }
    }
  }
  return paths;
}

}  // namespace toonstyle::testing
