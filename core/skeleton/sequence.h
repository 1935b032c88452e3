// A skeleton sequence: frames of 17 key points with fps and labels.
//
// Coordinates: `points` is #frames by 34, row f = [x^1, y^1, ..., x^17, y^17].
// A key point that is missing or below the importer's confidence threshold is
// NaN in both coordinates, and its `confidence` is 0; present points carry
// the source's confidence (1 where the source has none). The `space` says
// what the numbers are:
//   kWorld:    y up, any unit (`unit` names it, e.g. "cm"), e.g. a BVH
//              projected orthographically;
//   kImage:    pixels, y down, origin top-left (`image_width/height` if known);
//   kTemplate: unified to the template proportion (nnsf.md Eq. 4): y up,
//              template standing height 1, relative to the pelvis.
//
// Thread-safety: a plain value type; no internal synchronization.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "absl/status/status.h"

#include "core/skeleton/joints.h"

namespace toonstyle {

enum class CoordinateSpace { kWorld = 0, kImage = 1, kTemplate = 2 };

struct SkeletonSequence {
  std::string character;     // who moves (a style), may be empty
  std::string motion_class;  // what motion (a content), may be empty
  double fps = 30.0;
  CoordinateSpace space = CoordinateSpace::kWorld;
  std::string unit;          // free text, e.g. "cm", "px", "template"
  int image_width = 0;       // kImage only; 0 when unknown
  int image_height = 0;
  Eigen::MatrixXd points;      // #frames by 34
  Eigen::MatrixXd confidence;  // #frames by 17, in [0, 1]

  int num_frames() const { return static_cast<int>(points.rows()); }
  // Position of joint j in frame f (NaN when missing).
  Eigen::Vector2d at(int f, int j) const {
    return {points(f, 2 * j), points(f, 2 * j + 1)};
  }
  void set(int f, int j, const Eigen::Vector2d& p) {
    points(f, 2 * j) = p.x();
    points(f, 2 * j + 1) = p.y();
  }
  // Resizes to n frames, every point missing (NaN, confidence 0).
  void Resize(int n);
};

// "world", "image" or "template" (the names used by the file formats).
std::string_view CoordinateSpaceName(CoordinateSpace s);
// Inverse of CoordinateSpaceName; InvalidArgument for any other text.
absl::Status ParseCoordinateSpace(std::string_view name, CoordinateSpace* out);

// Upper bounds on what a sequence may hold; larger values mean corrupt input.
inline constexpr int kMaxSequenceFrames = 10'000'000;
inline constexpr double kMaxFps = 1000.0;
inline constexpr int kMaxImageSide = 1'000'000;
// Largest |coordinate| of a present key point the services accept at their
// API edge (pixels, cm, mm or template units): 1e7 cm is 100 km, so a larger
// value is corrupt input (1e300 squared is inf; distances and Eq. 4 would
// turn it into NaN later). ValidateSequence itself takes any finite value,
// so that files round-trip exactly.
inline constexpr double kMaxCoordinate = 1e7;

// Checks the invariants every consumer relies on: points #frames by 34 and
// confidence #frames by 17; 0 < fps <= kMaxFps, finite; #frames <=
// kMaxSequenceFrames; image size in [0, kMaxImageSide]; every point has both
// coordinates finite or both NaN; confidence in [0, 1] and 0 exactly where the
// point is NaN (a present point has confidence > 0). The message names the
// first offending frame and joint.
absl::Status ValidateSequence(const SkeletonSequence& seq);

// True when no point is missing (no NaN coordinate). Assumes valid shapes.
bool IsComplete(const SkeletonSequence& seq);

// OkStatus when IsComplete, else InvalidArgument naming the first missing
// frame and joint (e.g. for algorithms that cannot handle gaps).
absl::Status RequireComplete(const SkeletonSequence& seq);

// The frames of several sequences stacked in order (labels, fps and space
// from the first; e.g. all clips of one character, for its proportion).
// `seqs` must be non-empty and hold no null pointer.
SkeletonSequence ConcatenateFrames(const std::vector<const SkeletonSequence*>& seqs);

}  // namespace toonstyle
