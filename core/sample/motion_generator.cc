#include "core/sample/motion_generator.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Core>

#include "absl/strings/str_format.h"
#include "core/sample/rng.h"

namespace toonstyle::sample {
namespace {

using Eigen::Vector2d;
constexpr double kPi = std::numbers::pi;
// Height of the ankle key point above the ground while the foot is planted.
constexpr double kAnkleHeight = 7.0;
// Fixed oblique directions (radians from straight down, in the trunk frame)
// of the hips and shoulders; right (front) is +x. They make the planar view
// slightly three-quarter so left/right joints never coincide.
constexpr double kHipSpread = 0.6;
constexpr double kShoulderSpread = 1.0;
// Per-channel amplitude (radians) of the smooth clip noise.
constexpr double kNoiseAmplitude = 0.02;

// A planar pose as joint angles. Limb angles are absolute, measured from
// straight down, positive swinging forward (+x); trunk angles from straight
// up, positive leaning forward. Flexions bend the shin back, the forearm
// forward.
struct Pose {
  Vector2d pelvis = Vector2d::Zero();  // y is filled in by ground contact
  bool grounded = true;                // lowest ankle touches the ground
  double lift = 0;                     // extra pelvis height (bob, flight)
  double trunk = 0, chest = 0, head = 0;  // chest/head relative to trunk
  double thigh[2] = {0, 0}, knee[2] = {0, 0};         // [right, left]
  double shoulder[2] = {0, 0}, elbow[2] = {0, 0};     // [right, left]
};

Vector2d Down(double a) { return {std::sin(a), -std::cos(a)}; }
Vector2d Up(double a) { return {std::sin(a), std::cos(a)}; }

// Forward kinematics: joints.h order, pelvis at the pose's position.
std::array<Vector2d, kNumJoints> Kinematics(const SampleCharacterTraits& c,
                                            const Pose& p) {
  std::array<Vector2d, kNumJoints> j;
  const Vector2d o = p.pelvis;
  j[Index(Joint::kPelvis)] = o;
  const int hips[2] = {Index(Joint::kRHip), Index(Joint::kLHip)};
  for (int s = 0; s < 2; ++s) {
    const double side = s == 0 ? 1 : -1;
    const Vector2d hip = o + c.hip_offset * Down(p.trunk + side * kHipSpread);
    const Vector2d knee = hip + c.thigh * Down(p.thigh[s]);
    j[hips[s]] = hip;
    j[hips[s] + 1] = knee;
    j[hips[s] + 2] = knee + c.shin * Down(p.thigh[s] - p.knee[s]);
  }
  const double chest = p.trunk + p.chest;
  j[Index(Joint::kSpine)] = o + c.spine * Up(p.trunk);
  j[Index(Joint::kThorax)] = j[Index(Joint::kSpine)] + c.chest * Up(chest);
  // Neck and head are one straight segment (the head tilt turns both), so
  // thorax-head is as rigid as neck-head: joints.h hangs the head off the
  // thorax, nnsf.md off the neck, and the lengths stay exact either way.
  const Vector2d neck_dir = Up(chest + p.head);
  j[Index(Joint::kNeck)] = j[Index(Joint::kThorax)] + c.neck * neck_dir;
  j[Index(Joint::kHead)] = j[Index(Joint::kNeck)] + c.head * neck_dir;
  const int shoulders[2] = {Index(Joint::kRShoulder), Index(Joint::kLShoulder)};
  for (int s = 0; s < 2; ++s) {
    const double side = s == 0 ? 1 : -1;
    const Vector2d sh = j[Index(Joint::kThorax)] +
                        c.shoulder_offset * Down(chest + side * kShoulderSpread);
    const Vector2d elbow = sh + c.upper_arm * Down(p.shoulder[s]);
    j[shoulders[s]] = sh;
    j[shoulders[s] + 1] = elbow;
    j[shoulders[s] + 2] = elbow + c.forearm * Down(p.shoulder[s] + p.elbow[s]);
  }
  // Ground contact: shift vertically so the lowest ankle stands on y = 0.
  double dy = p.lift;
  if (p.grounded) {
    const double low =
        std::min(j[Index(Joint::kRAnkle)].y(), j[Index(Joint::kLAnkle)].y());
    dy += kAnkleHeight - low;
  }
  for (Vector2d& v : j) v.y() += dy;
  return j;
}

// Per-clip variation: phase, amplitude and tempo jitter, smooth angle noise.
struct ClipVariation {
  double phase = 0, amp = 1, tempo = 1;
  // 11 channels (trunk, chest, head, thighs, knees, shoulders, elbows), each
  // the sum of two slow sinusoids.
  std::array<std::array<double, 4>, 11> noise{};  // {f1, p1, f2, p2}

  double Noise(int ch, double t) const {
    const auto& n = noise[ch];
    return kNoiseAmplitude * 0.5 *
           (std::sin(2 * kPi * n[0] * t + n[1]) +
            std::sin(2 * kPi * n[2] * t + n[3]));
  }
};

ClipVariation MakeVariation(uint64_t seed, uint64_t character, int motion,
                            int clip) {
  internal::Rng rng(seed, character,
                    static_cast<uint64_t>(motion), static_cast<uint64_t>(clip));
  ClipVariation v;
  v.phase = rng.Uniform(0, 2 * kPi);
  v.amp = rng.Uniform(0.95, 1.05);
  v.tempo = rng.Uniform(0.97, 1.03);
  for (auto& n : v.noise) {
    n = {rng.Uniform(0.2, 1.2), rng.Uniform(0, 2 * kPi), rng.Uniform(0.2, 1.2),
         rng.Uniform(0, 2 * kPi)};
  }
  return v;
}

double Smooth(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// Standing posture of the character: the base every motion starts from.
Pose Rest(const SampleCharacterTraits& c) {
  Pose p;
  p.trunk = c.lean;
  p.chest = c.slouch;
  p.head = c.head_tilt;
  p.thigh[0] = p.thigh[1] = 0.02;
  p.knee[0] = p.knee[1] = 0.05;
  p.shoulder[0] = p.shoulder[1] = c.arm_rest;
  p.elbow[0] = p.elbow[1] = 0.15;
  return p;
}

struct MotionContext {
  const SampleCharacterTraits& c;
  const ClipVariation& v;
  double duration;  // clip length in seconds
};

// Walk (run = true: faster, bigger, bent arms, airborne bob).
Pose Gait(const MotionContext& m, double t, bool run) {
  const auto& c = m.c;
  Pose p = Rest(c);
  const double f = (run ? 1.4 : 0.9) * c.tempo * m.v.tempo;
  const double phi = 2 * kPi * f * t + m.v.phase;
  const double hip_amp = (run ? 0.6 : 0.38) * c.stride * m.v.amp;
  const double arm_amp = (run ? 0.6 : 0.35) * c.arm_swing * m.v.amp;
  for (int s = 0; s < 2; ++s) {
    const double ph = phi + s * kPi;  // left leg half a cycle behind
    p.thigh[s] = 0.05 + hip_amp * std::sin(ph);
    // The knee bends most mid-swing, when the thigh moves forward (cos > 0).
    const double swing = std::max(0.0, std::cos(ph));
    p.knee[s] = (run ? 0.3 : 0.1) +
                (run ? 1.1 : 0.55) * c.knee_lift * m.v.amp * swing * swing;
    // Arms swing opposite to the leg of the same side.
    p.shoulder[s] = c.arm_rest - arm_amp * std::sin(ph);
    p.elbow[s] = run ? 1.3 : 0.2 + 0.2 * c.arm_swing * std::max(0.0, -std::sin(ph));
  }
  p.trunk += (run ? 0.15 : 0.0) + 0.03 * std::sin(2 * phi);
  const double step = 4 * (c.thigh + c.shin) * std::sin(hip_amp) * 0.85;
  p.pelvis.x() = step * f * t;  // constant speed: x strictly increasing
  p.lift = (run ? 3.0 : 1.0) * c.bounce * 0.5 * (1 + std::sin(2 * phi));
  return p;
}

Pose Jump(const MotionContext& m, double t) {
  const auto& c = m.c;
  Pose p = Rest(c);
  const double d = std::min(1.6 / (c.tempo * m.v.tempo), 0.9 * m.duration);
  const double slack = m.duration - d;
  const double t0 = slack * (0.5 + 0.2 * std::sin(m.v.phase) * 0.5);
  const double s = std::clamp((t - t0) / d, 0.0, 1.0);
  // Crouch depth over the jump: down, extend, tuck in flight, absorb, recover.
  double crouch = 0, arms_up = 0;
  if (s < 0.3) {
    crouch = Smooth(s / 0.3);
  } else if (s < 0.4) {
    crouch = 1 - Smooth((s - 0.3) / 0.1);
    arms_up = Smooth((s - 0.3) / 0.1);
  } else if (s < 0.7) {
    const double u = (s - 0.4) / 0.3;
    crouch = 0.35 * c.knee_lift * std::sin(kPi * u);
    arms_up = 1 - 0.5 * Smooth(u);
    p.grounded = false;
    // Ballistic apex; the take-off leg pose sets the base height.
    p.lift = 35 * c.jump_height * m.v.amp * 4 * u * (1 - u);
  } else if (s < 0.82) {
    crouch = 0.8 * Smooth((s - 0.7) / 0.12);
    arms_up = 0.5 * (1 - Smooth((s - 0.7) / 0.12));
  } else {
    crouch = 0.8 * (1 - Smooth((s - 0.82) / 0.18));
  }
  for (int side = 0; side < 2; ++side) {
    p.thigh[side] += 0.9 * crouch;
    p.knee[side] += 1.6 * crouch;
    p.shoulder[side] += -0.6 * crouch * (1 - arms_up) +
                        2.2 * std::min(c.arm_swing, 1.3) * arms_up;
  }
  p.trunk += 0.5 * crouch;
  if (!p.grounded) {
    // In flight the pelvis follows the parabola above its standing height
    // (the height at take-off and touch-down, where crouch is 0), whatever
    // the tucked legs do.
    p.lift += Kinematics(c, Rest(c))[Index(Joint::kPelvis)].y();
  }
  return p;
}

Pose Wave(const MotionContext& m, double t) {
  const auto& c = m.c;
  Pose p = Rest(c);
  const double f = 1.6 * c.tempo * m.v.tempo;
  const double phi = 2 * kPi * f * t + m.v.phase;
  // Raise over the first 12% of the clip, lower over the last 8%.
  const double up = Smooth(t / (0.12 * m.duration)) *
                    Smooth((m.duration - t) / (0.08 * m.duration));
  const double wave = up * 0.4 * c.arm_swing * m.v.amp * std::sin(phi);
  p.shoulder[0] = c.arm_rest + up * (2.7 - c.arm_rest) + 0.3 * wave;
  p.elbow[0] = 0.15 + up * 0.35 + wave;
  p.shoulder[1] = c.arm_rest + 0.04 * std::sin(0.5 * phi);
  for (int s = 0; s < 2; ++s) {
    p.knee[s] += 0.08 * c.bounce * 0.5 * (1 + std::sin(2 * phi));
    p.thigh[s] += 0.5 * 0.08 * c.bounce * 0.5 * (1 + std::sin(2 * phi));
  }
  p.head += 0.05 * up;  // look a little toward the raised hand
  return p;
}

Pose Kick(const MotionContext& m, double t) {
  const auto& c = m.c;
  Pose p = Rest(c);
  const double d = std::min(1.2 / (c.tempo * m.v.tempo), 0.9 * m.duration);
  const double t0 = (m.duration - d) * (0.5 + 0.1 * std::sin(m.v.phase));
  const double s = std::clamp((t - t0) / d, 0.0, 1.0);
  const double raise = std::sin(kPi * s);  // 0 -> 1 -> 0
  // Chamber (knee bent) on the way up, extend at the top.
  const double chamber = s < 0.5 ? std::sin(2 * kPi * s) : 0.0;
  p.thigh[0] += std::min(1.6, (0.7 + 0.6 * c.knee_lift) * m.v.amp) * raise;
  p.knee[0] += 1.2 * chamber;
  p.trunk -= 0.15 * raise;
  p.shoulder[0] += -0.5 * c.arm_swing * raise;
  p.shoulder[1] += 0.7 * c.arm_swing * raise;
  p.elbow[0] += 0.4 * raise;
  p.elbow[1] += 0.4 * raise;
  return p;
}

void AddNoise(const ClipVariation& v, double t, Pose* p) {
  int ch = 0;
  p->trunk += v.Noise(ch++, t);
  p->chest += v.Noise(ch++, t);
  p->head += v.Noise(ch++, t);
  for (int s = 0; s < 2; ++s) {
    p->thigh[s] += v.Noise(ch++, t);
    p->knee[s] += v.Noise(ch++, t);
    p->shoulder[s] += v.Noise(ch++, t);
    p->elbow[s] += v.Noise(ch++, t);
  }
}

int MotionIndex(std::string_view name) {
  for (size_t i = 0; i < kSupportedMotionClasses.size(); ++i) {
    if (kSupportedMotionClasses[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::string UnknownClassMessage(std::string_view name) {
  std::string supported;
  for (std::string_view c : kSupportedMotionClasses) {
    if (!supported.empty()) supported += ", ";
    supported += c;
  }
  return absl::StrFormat("unknown motion class \"%s\"; supported: %s",
                         std::string(name), supported);
}

// Seeds a character's clip variations by its name (FNV-1a, identical on
// every platform, unlike std::hash), so custom traits work too.
uint64_t CharacterKey(const SampleCharacterTraits& c) {
  uint64_t h = 0xCBF29CE484222325ull;
  for (unsigned char ch : c.name) h = (h ^ ch) * 0x100000001B3ull;
  return h;
}

}  // namespace

bool SampleOptions::IsValid(std::string* error) const {
  auto fail = [error](std::string msg) {
    if (error != nullptr) *error = std::move(msg);
    return false;
  };
  if (num_characters < 1 || num_characters > 64) {
    return fail(absl::StrFormat("num_characters must be in 1..64, got %d",
                                num_characters));
  }
  if (motion_classes.empty()) return fail("motion_classes is empty");
  for (size_t i = 0; i < motion_classes.size(); ++i) {
    if (MotionIndex(motion_classes[i]) < 0) {
      return fail(absl::StrFormat("motion_classes[%d]: %s", i,
                                  UnknownClassMessage(motion_classes[i])));
    }
    for (size_t k = 0; k < i; ++k) {
      if (motion_classes[k] == motion_classes[i]) {
        return fail(absl::StrFormat("motion_classes[%d]: duplicate \"%s\"", i,
                                    motion_classes[i]));
      }
    }
  }
  if (clips_per_pair < 1 || clips_per_pair > 100) {
    return fail(absl::StrFormat("clips_per_pair must be in 1..100, got %d",
                                clips_per_pair));
  }
  if (frames_per_clip < 2 || frames_per_clip > 100000) {
    return fail(absl::StrFormat("frames_per_clip must be in 2..100000, got %d",
                                frames_per_clip));
  }
  if (!std::isfinite(fps) || fps <= 0 || fps > 240) {
    return fail(absl::StrFormat("fps must be in (0, 240], got %g", fps));
  }
  return true;
}

absl::StatusOr<SkeletonSequence> GenerateClip(
    const SampleCharacterTraits& character, std::string_view motion_class,
    int clip_index, const SampleOptions& options) {
  const int motion = MotionIndex(motion_class);
  if (motion < 0) {
    return absl::InvalidArgumentError(UnknownClassMessage(motion_class));
  }
  std::string error;
  if (!options.IsValid(&error)) {
    return absl::InvalidArgumentError("sample options: " + error);
  }
  const int n = options.frames_per_clip;
  const ClipVariation v =
      MakeVariation(options.seed, CharacterKey(character), motion, clip_index);
  const MotionContext m{character, v, (n - 1) / options.fps};

  SkeletonSequence seq;
  seq.character = character.name;
  seq.motion_class = std::string(motion_class);
  seq.fps = options.fps;
  seq.space = CoordinateSpace::kWorld;
  seq.unit = "cm";
  seq.points.resize(n, kFeatureDim);
  seq.confidence = Eigen::MatrixXd::Ones(n, kNumJoints);
  for (int f = 0; f < n; ++f) {
    const double t = f / options.fps;
    Pose p;
    switch (motion) {
      case 0: p = Gait(m, t, /*run=*/false); break;
      case 1: p = Gait(m, t, /*run=*/true); break;
      case 2: p = Jump(m, t); break;
      case 3: p = Wave(m, t); break;
      default: p = Kick(m, t); break;
    }
    AddNoise(v, t, &p);
    const auto joints = Kinematics(character, p);
    for (int j = 0; j < kNumJoints; ++j) seq.set(f, j, joints[j]);
  }
  return seq;
}

absl::StatusOr<std::vector<SkeletonSequence>> GenerateSampleLibrary(
    const SampleOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) {
    return absl::InvalidArgumentError("sample options: " + error);
  }
  std::vector<SkeletonSequence> out;
  for (const SampleCharacterTraits& c :
       SampleCharacters(options.num_characters, options.seed)) {
    for (const std::string& cls : options.motion_classes) {
      for (int k = 0; k < options.clips_per_pair; ++k) {
        absl::StatusOr<SkeletonSequence> clip = GenerateClip(c, cls, k, options);
        if (!clip.ok()) return clip.status();
        out.push_back(*std::move(clip));
      }
    }
  }
  return out;
}

}  // namespace toonstyle::sample
