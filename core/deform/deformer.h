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
// With options.subkeys.enabled (the default), the handles also include the subkey points
// of the 8 limbs (subkeys.h; paper Section 5.2-5.3): handles = 17 key points,
// then the anchors, then the #S subkeys, factorized once together. Deform
// places them on the frame's Bezier spines (stateless, so frames may be
// deformed in any order and on any thread); a caller running the paper's
// frame-to-frame SubkeyTracker passes its targets to DeformWithSubkeys.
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
#include "core/deform/subkeys.h"

namespace toonstyle::deform {

struct DeformerOptions {
  MeshOptions mesh;
  ArapOptions arap;
  SubkeyOptions subkeys;  // on by default (see the README's measurements)
};

// Body parts drawn back to front when nothing else decides: legs, torso,
// head, arms (a front-facing drawing's arms cross in front of its body).
std::array<int, kNumBodyParts> RestDepthOrder();

class CharacterDeformer;

// How well a deformed frame keeps the drawn limbs' widths (the paper's Fig. 8
// comparison): per limb, the mean over samples t of |log(w / w_rest)|, w the
// width of the deformed mesh's limb triangles perpendicular to the frame's
// spine (keypoints, omega) and w_rest the rest mesh's across the rest spine
// (MeshWidthProfile). t: #T samples in (0, 1). NaN for a limb with no
// sample measured in both. Returns kNumLimbs values.
Eigen::VectorXd LimbWidthChange(const CharacterDeformer& deformer, const Eigen::MatrixXd& keypoints,
                                const LimbOmegas& omega, const Eigen::MatrixXd& vertices, const Eigen::VectorXd& t);

class CharacterDeformer {
 public:
  // Errors: an invalid character, a mask the mesher rejects, ARAP failures
  // (a key point off the drawing by more than options.arap.snap_distance).
  static absl::StatusOr<CharacterDeformer> Create(const Character& character,
                                                  const DeformerOptions& options = {});

  // Deformed vertices (#V by 2, character image pixels) for this frame's key
  // points (17 by 2, the same pixels: e.g. RetargetToCharacter's frames).
  // With subkeys, they follow the spines of the rig's rest omega.
  absl::Status Deform(const Eigen::MatrixXd& keypoints, Eigen::MatrixXd* vertices,
                      ArapSolveInfo* info = nullptr) const;
  // The same with this frame's omega per limb (e.g. LimbOmegaKeys::At(f, ...)).
  absl::Status Deform(const Eigen::MatrixXd& keypoints, const LimbOmegas& omega, Eigen::MatrixXd* vertices,
                      ArapSolveInfo* info = nullptr) const;
  // The same with the subkeys' targets given (#S by 2, e.g. from a
  // SubkeyTracker over subkeys()); #S = 0 when subkeys are off.
  absl::Status DeformWithSubkeys(const Eigen::MatrixXd& keypoints, const Eigen::MatrixXd& subkey_targets,
                                 Eigen::MatrixXd* vertices, ArapSolveInfo* info = nullptr) const;

  // Triangles back to front for a depth order of the parts (`rank[p]`: the
  // larger, the nearer; ties keep the mesh order).
  std::vector<int> DrawOrder(const std::array<int, kNumBodyParts>& rank) const;

  const Character& character() const { return character_; }
  const Mesh& mesh() const { return mesh_; }
  const Eigen::VectorXi& parts() const { return parts_; }  // #F BodyPart per triangle
  const ArapData& arap() const { return arap_; }
  int num_anchors() const { return static_cast<int>(anchor_follow_.size()); }
  // The subkey rig (points empty when subkeys are off).
  const SubkeyRig& subkeys() const { return subkeys_; }
  int num_subkeys() const { return static_cast<int>(subkeys_.points.size()); }

 private:
  CharacterDeformer() = default;
  Character character_;
  Mesh mesh_;
  Eigen::VectorXi parts_;
  ArapData arap_;
  Eigen::MatrixXd anchor_rest_;     // #anchors by 2
  std::vector<int> anchor_follow_;  // key point each anchor follows
  SubkeyRig subkeys_;
};

}  // namespace toonstyle::deform
