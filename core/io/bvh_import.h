// From a parsed BVH clip to a SkeletonSequence of the 17 key points
// (nnsf.md section 1): orthographic projection and joint-name mapping.
//
// Camera convention (Y up; Z-up files are first turned Y-up, see UpAxis):
// image = first two rows of Rx(elevation) * Ry(azimuth) * p, i.e. the
// character is turned by `azimuth` about +Y (right-handed, +Z toward +X),
// tilted by `elevation` and viewed from +Z looking toward -Z. Image x is the
// camera's right (+X at azimuth 0), image y its up. So azimuth 0 shows the
// front of a character facing +Z (usual mocap), with its left on image +x;
// azimuth 90 maps world +Z to image +x (a left side view of that
// character); elevation > 0 looks down from above.
//
// Mapping rules (case-insensitive, separators ignored, side from a
// Left/Right/L/R prefix or suffix) are in core/io/README.md.
//
// Thread-safety: pure functions over their arguments.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/io/bvh.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::io {

struct OrthoCamera {
  double azimuth_deg = 0.0;    // turn about the up axis, see header comment
  double elevation_deg = 0.0;  // > 0: camera above, looking down
  // If true, azimuth is measured from the character's facing in frame 0
  // (from its hips and shoulders), so azimuth 0 is always a front view.
  bool relative_to_facing = false;
};

enum class UpAxis {
  kAuto = 0,  // Y or Z, whichever the frame-0 pelvis->head vector follows
  kY,         // BVH convention
  kZ,         // some exporters (e.g. AnimatedDrawings' fair1 clips)
};

struct BvhImportOptions {
  OrthoCamera camera;                           // projection
  UpAxis up_axis = UpAxis::kAuto;               // world up direction
  std::map<std::string, std::string> joint_map; // key point -> BVH joint name
  std::string character;                        // copied to the sequence
  std::string motion_class;                     // copied to the sequence
  std::string unit = "cm";                      // the file's length unit
};

struct BvhImport {
  SkeletonSequence sequence;  // kWorld, y up, fps = 1 / frame_time
  // #frames by 17: each key point's depth toward the viewer through the
  // camera (larger = nearer), in the file's unit; what the renderer orders a
  // drawn character's overlapping parts by.
  Eigen::MatrixXd depth;
  // Key point name -> BVH joint used, or a description of the fallback
  // (e.g. "midpoint(pelvis, thorax)").
  std::map<std::string, std::string> mapping;
  std::vector<std::string> warnings;  // fallbacks taken, detected up axis
};

// The BVH joint (or fallback) behind each of the 17 key points, as indices
// into the skeleton; a derived point is the midpoint of `a` and `b`.
struct KeyPointSource {
  int a = -1;
  int b = -1;  // -1 unless derived as a midpoint
  std::string description;
};

// Resolves the mapping without projecting (exposed for tools and tests).
// Errors: an override naming an unknown key point or BVH joint, or a key
// point that neither the rules nor the overrides can place away from its
// parent key point (NotFound, naming the key point; no bone of the 17-point
// tree is ever zero on frame 0).
absl::StatusOr<std::vector<KeyPointSource>> MapBvhJoints(
    const BvhClip& clip, const std::map<std::string, std::string>& joint_map,
    std::vector<std::string>* warnings);

// Projects every frame and maps it to the 17 key points (confidence 1).
// InvalidArgument for a camera angle that is not finite or beyond +-360
// degrees, and for a projected key point that is not finite (naming the
// frame and key point).
absl::StatusOr<BvhImport> ImportBvh(const BvhClip& clip,
                                    const BvhImportOptions& options);

// Image position of world point p (already Y-up) under `camera` with the
// facing correction `extra_azimuth_deg` (0 unless relative_to_facing).
Eigen::Vector2d ProjectOrtho(const OrthoCamera& camera,
                             double extra_azimuth_deg,
                             const Eigen::Vector3d& p);
// The same projection's depth toward the viewer (the camera looks along -z
// of its frame: larger = nearer).
double DepthOrtho(const OrthoCamera& camera, double extra_azimuth_deg, const Eigen::Vector3d& p);

// Labels of a clip named "<prefix>_<content>_<style>_<take>" (Bandai-1:
// "dataset-1_walk_happy_002"). Split from the right: take is the last
// field, style the one before, content the one before that, prefix the
// rest (may contain '_'); content and style may contain '-'.
struct ClipLabels {
  std::string prefix;
  std::string content;
  std::string style;
  std::string take;
};
absl::StatusOr<ClipLabels> ParseLabeledClipName(std::string_view stem);

}  // namespace toonstyle::io
