// A drawn character ready to be posed: its mesh (mesh.h), body-part labels
// (character.h), and the two-step ARAP factorization (arap.h) for its
// handles, built once; each frame is one ArapSolve.
//
// Handles: the 17 key points of the rest pose, plus anchors so that every
// piece of a drawing in several pieces is held by at least two handles
// (ARAP cannot place a piece it has no grip on): a piece without key points
// gets two anchors (its two vertices farthest apart), a piece with one gets
// one (its vertex farthest from that key point); an anchor follows the
// translation of the key point nearest to it in the rest pose, so a loose
// piece (a hat, a detached hand) moves rigidly with the body part it belongs
// to.
//
// Thread-safety: immutable after Create; Deform (const) may run from several
// threads at once.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/deform/arap.h"
#include "core/deform/character.h"
#include "core/deform/mesh.h"

namespace toonstyle::deform {

struct DeformerOptions {
  MeshOptions mesh;
  ArapOptions arap;
};

// Body parts drawn back to front when nothing else decides: legs, torso,
// head, arms (a front-facing drawing's arms cross in front of its body).
std::array<int, kNumBodyParts> RestDepthOrder();

class CharacterDeformer {
 public:
  // Errors: an invalid character, a mask the mesher rejects, ARAP failures
  // (a key point off the drawing by more than options.arap.snap_distance).
  static absl::StatusOr<CharacterDeformer> Create(const Character& character,
                                                  const DeformerOptions& options = {});

  // Deformed vertices (#V by 2, character image pixels) for this frame's key
  // points (17 by 2, the same pixels: e.g. RetargetToCharacter's frames).
  absl::Status Deform(const Eigen::MatrixXd& keypoints, Eigen::MatrixXd* vertices,
                      ArapSolveInfo* info = nullptr) const;

  // Triangles back to front for a depth order of the parts (`rank[p]`: the
  // larger, the nearer; ties keep the mesh order).
  std::vector<int> DrawOrder(const std::array<int, kNumBodyParts>& rank) const;

  const Character& character() const { return character_; }
  const Mesh& mesh() const { return mesh_; }
  const Eigen::VectorXi& parts() const { return parts_; }  // #F BodyPart per triangle
  const ArapData& arap() const { return arap_; }
  int num_anchors() const { return static_cast<int>(anchor_follow_.size()); }

 private:
  CharacterDeformer() = default;
  Character character_;
  Mesh mesh_;
  Eigen::VectorXi parts_;
  ArapData arap_;
  Eigen::MatrixXd anchor_rest_;     // #anchors by 2
  std::vector<int> anchor_follow_;  // key point each anchor follows
};

}  // namespace toonstyle::deform
