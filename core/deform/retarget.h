// A skeleton sequence's motion on a drawn character's own bones (issue 8,
// "Retargeting"; the inverse of the paper's Eq. 4 by bone directions).
//
// Whatever the input's proportions (a BVH performer, a translation in
// template space, an extracted cartoon), every frame keeps the drawing's bone
// lengths: each bone takes the direction it has in the sequence (in the
// image plane) and the length it has in the character's rest pose, so the
// drawn limbs are never stretched or shrunk by the motion. Root travel is
// scaled by the ratio of standing heights; the feet the source has on the
// ground stay planted on the drawing's ground line (the rest pose's lowest
// ankle), through core/skeleton/contacts.h KeepContactsRoot.
//
// Output: #frames by 34 key points in the character image's pixels (x right,
// y down), relative to the drawing: frame 0's pelvis is where the rest
// pose's is, unless the source starts elsewhere relative to its ground.
//
// Thread-safety: a pure function.
#pragma once

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/deform/character.h"
#include "core/skeleton/sequence.h"

namespace toonstyle::deform {

struct RetargetOptions {
  // Keep the source's foot contacts (else the root follows the source's
  // pelvis path, scaled).
  bool keep_contacts = true;
};

// Errors: an invalid or incomplete sequence (a missing key point: fill it
// first), one frame only is fine; a character whose rest pose has a
// zero-length bone.
absl::StatusOr<Eigen::MatrixXd> RetargetToCharacter(const SkeletonSequence& seq, const Character& character,
                                                    const RetargetOptions& options = {});

}  // namespace toonstyle::deform
