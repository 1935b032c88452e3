// Labelled BVH dataset folders the tests write themselves, for the
// style-translation evaluation (core/harness/dataset.h): files
// <prefix>_<content>_<style>_<take>.bvh (io::ParseLabeledClipName) of a
// procedural human-like motion on a given rig, frame rate and up axis.
//
// Contents (one cycle frequency each, scaled by the style's tempo):
//   walk   legs swing opposite (0.9 Hz stride cycle, swing knee bent), arms
//          swing opposite to the legs, the root walks forward at the speed
//          the stance foot moves back, and bobs so the lower ankle stays on
//          the ground;
//   wave   the right arm raised to the side, the forearm waving in the
//          frontal plane (1.5 Hz), knees bending slightly, the left arm
//          hanging; the feet stay planted;
//   squat  hips and knees bend (0.5 Hz, thighs to 65 degrees), the hips go
//          down and back over planted feet, the trunk leans and the arms
//          reach forward with the depth.
// Styles differ in trunk lean (every spine joint turned forward or back, the
// neck and head following by 40%), arm amplitude (swing, wave, reach) and
// tempo.
// Each take varies by a seeded draw: phase, heading (+-20 degrees about up),
// arm amplitude (+-6%), tempo (+-4%), lean (+-2 degrees) and length (+-0.5 s,
// within [2, 4] s), so takes of a cell differ.
//
// The motion drives joints by their CMU / Mixamo names: Hips, Left/Right
// UpLeg, Leg, Foot, Arm, ForeArm (required), LowerBack, Spine*, Neck*, Head
// (when present). Every segment's rest direction is taken from the rig's
// offsets, so thighs that splay in the rest pose (CMU) are brought
// vertical and T-pose arms are lowered; rotations are written as local
// joint rotations (BVH channels, degrees).
//
// Thread-safety: pure functions over their arguments (writing files).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "tests/support/bvh_rig.h"

namespace toonstyle::testing {

struct SyntheticStyle {
  std::string name;      // no '_' (it separates the file name's labels)
  double lean_deg = 0;   // forward trunk lean (< 0: leaning back)
  double arm_scale = 1;  // x the content's arm amplitude
  double tempo = 1;      // x the content's cycle frequency
};

// The built-in styles: normal, proud, tired, happy, sneaky, angry.
std::vector<SyntheticStyle> BuiltInStyles();
// The built-in styles of these names, in this order (ADD_FAILURE for an
// unknown name, which is left out).
std::vector<SyntheticStyle> BuiltInStyles(const std::vector<std::string>& names);

// One clip's motion.
struct SyntheticClip {
  std::string content = "walk";  // walk, wave or squat
  SyntheticStyle style;
  double seconds = 3;      // length
  double phase = 0;        // radians, where the cycle starts
  double heading_deg = 0;  // facing and walking direction, about up from +Z
};

// The motion of `clip` on `rig`. Errors (InvalidArgument): an unknown
// content, or a required joint missing or without a child.
absl::StatusOr<RigMotion> SyntheticMotion(const Rig& rig, const SyntheticClip& clip);

// What Rig::Text needs to write `clip` at `fps` (frames = round(seconds x
// fps), frame_time = 1 / fps).
absl::StatusOr<BvhWriteOptions> SyntheticClipOptions(const Rig& rig, const SyntheticClip& clip,
                                                     double fps, bool z_up);

struct SyntheticDataset {
  Rig rig = CmuRig();
  double fps = 30;
  bool z_up = false;
  std::vector<SyntheticStyle> styles = BuiltInStyles({"normal", "proud", "tired"});
  std::vector<std::string> contents = {"walk", "wave", "squat"};
  int takes = 1;       // per (style, content)
  double seconds = 3;  // mean clip length
  uint64_t seed = 1;   // the per-take variation
  std::string prefix = "synth";
};

// The clip of take `take` of (style, content) with its seeded variation.
SyntheticClip SyntheticTake(const SyntheticDataset& spec, int style, int content, int take);

// Writes every clip of `spec` into `dir` (created if missing) as
// <prefix>_<content>_<style>_<take>.bvh, take numbered from 001; returns the
// paths in writing order (style, content, take). Errors: a label holding
// '_' or empty, a bad fps or take count, the errors of SyntheticMotion, a
// file that cannot be written.
absl::StatusOr<std::vector<std::string>> WriteSyntheticDataset(const std::string& dir,
                                                               const SyntheticDataset& spec);

}  // namespace toonstyle::testing
