// Depth order of a drawn character's body parts, per frame (issue 8, paper
// Section 5): which parts are drawn over which where they overlap.
//
// Three sources, applied in this order:
//   1. the rest order (RestDepthOrder in deformer.h: legs, torso, head,
//      arms, back to front) when nothing else is known;
//   2. the source's depth, when the sequence has one (a BVH seen through the
//      import camera: #frames by 17, larger = nearer the viewer, in the
//      sequence's units): a part's depth is the mean of its bones'
//      midpoints; parts are reordered from the rest order only where their
//      depths differ by more than `tie` (so near-equal parts do not flicker);
//   3. a user's explicit constraints per frame range (in the spirit of
//      Sykora et al. 2010, "Adding depth to cartoons using sparse depth
//      (in)equalities"): over the range the listed parts are drawn back to
//      front in the listed order; every unlisted part keeps its place, the
//      places the listed parts held are given to them in the listed order.
//      Ranges apply in the given order, so a later one wins where they
//      overlap.
//
// Ranks: PartRanks[p] is part p's place, 0 = drawn first (farthest); what
// CharacterDeformer::DrawOrder takes.
//
// Thread-safety: pure functions.
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/deform/character.h"

namespace toonstyle::deform {

using PartRanks = std::array<int, kNumBodyParts>;

struct DepthOrderRange {
  int first_frame = 0;
  int last_frame = -1;  // inclusive; -1 = to the end of the clip
  std::vector<BodyPart> back_to_front;  // two or more distinct parts
};

// "l_forearm" -> BodyPart::kLForearm (kBodyPartNames); InvalidArgument
// listing the names otherwise.
absl::StatusOr<BodyPart> ParseBodyPart(std::string_view name);

struct DepthOrderOptions {
  // Depth differences up to this fraction of the frame's 2-D skeleton
  // height count as ties (the rest order decides).
  double tie = 0.02;
};

// Ranks for every frame of a clip of num_frames (>= 1).
//   points: #frames by 34 (x, y of the 17 key points), for the tie scale;
//           may be empty when depth is empty
//   depth:  #frames by 17 or empty (no depth: rest order)
// Errors (InvalidArgument naming the field): shapes, non-finite depth, a
// range outside the clip or reversed, fewer than two parts, a part twice.
absl::StatusOr<std::vector<PartRanks>> FrameDepthRanks(int num_frames, const Eigen::MatrixXd& points,
                                                       const Eigen::MatrixXd& depth,
                                                       const std::vector<DepthOrderRange>& ranges,
                                                       const DepthOrderOptions& options = {});

// Ranks from one frame's depth (17 values, larger = nearer), starting from
// `base` and swapping neighbours only where the depth says so by more than
// `tie` (same units as depth).
PartRanks RanksFromDepth(const Eigen::VectorXd& joint_depth, const PartRanks& base, double tie);

// `ranks` with the range's constraint applied (see the header comment).
PartRanks ApplyOrder(const PartRanks& ranks, const std::vector<BodyPart>& back_to_front);

}  // namespace toonstyle::deform
