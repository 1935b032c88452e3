// Subkey points (Liang, Xiao & Zhuang 2012, Sections 5.2-5.3; issue 8):
// extra ARAP handles along each limb's Bezier spine (limb_model.h), so a
// limb keeps its drawn width and bend instead of being held at its two end
// points only.
//
//   Eq. 11  initial positions: n points per limb bone at t_i = i / (n + 1)
//           on the rest spine; each starts at the mesh vertex nearest the
//           spine point B_rest(t_i) ("nearest-vertex start"), so the handle
//           sits on a vertex; its own spine parameter is the closest point
//           of that vertex on the rest spine, and its small offset from the
//           spine is kept in the bone's frame.
//   Eq. 12  frame update: the spine point is carried by the similarity
//           transform of its bone (P0, P2) from the previous pose to this
//           one (z -> P0' + (P2' - P0') / (P2 - P0) (z - P0), complex numbers).
//   Eq. 13-14  fitted back onto this frame's spine by closest point (a
//           cubic in t solved in closed form, ClosestParameter); the target
//           is that spine point plus the offset carried by the bone.
//
// Two ways to run Eq. 12, and why both exist:
//   * SubkeyTracker: the paper's frame-to-frame update; frame f starts from
//     frame f-1's parameters (state). Frames must come in order, from one
//     thread; the first Update starts from the rest pose.
//   * SubkeyTargets (stateless): carries the rest spine point by the rest ->
//     frame bone transform, then projects. Any frame, any order, any thread:
//     what CharacterDeformer::Deform and the renderer's worker threads use.
// Because omega is relative to the bone (Eq. 10), the similarity carries the
// rest spine exactly onto the frame's spine when omega is unchanged; the two
// variants then agree to rounding (tested). They differ only while omega
// changes along the sequence (LimbOmegaKeys): the tracker's parameters
// drift with the curve's reshaping from frame to frame (path dependent),
// the stateless ones are re-derived from the rest pose each frame.
//
// Shapes: keypoints 17 by 2; targets #S by 2 (#S = SubkeyRig::points.size()).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/deform/character.h"
#include "core/deform/limb_model.h"

namespace toonstyle::deform {

struct SubkeyOptions {
  // Add subkey handles to the deformer (DeformerOptions::subkeys). On by
  // default: toonstyle-deform-eval measured lower mean distortion and limb
  // width change on every character x motion (core/deform/README.md).
  bool enabled = true;
  // Subkey points per limb bone, 1..32 (t_i = i / (n + 1)).
  int points_per_bone = 3;
  // A limb's omega from the caller instead of FitLimbOmega.
  std::array<std::optional<Omega>, kNumLimbs> omega_override;
  // A subkey whose nearest mesh vertex is farther than this (px) from its
  // spine point is left out (the spine leaves the drawing there).
  double max_vertex_distance = 20.0;
  LimbFitOptions fit;

  bool IsValid(std::string* error) const;
};

struct SubkeyPoint {
  int limb = 0;                 // 0..kNumLimbs-1
  double t_nominal = 0;         // Eq. 11's t_i
  int vertex = -1;              // the nearest mesh vertex (its rest position is the handle)
  Eigen::Vector2d rest = Eigen::Vector2d::Zero();
  double t_rest = 0;            // closest point of `rest` on the rest spine
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();  // rest - B_rest(t_rest)
};

struct SubkeyRig {
  Eigen::MatrixXd rest_keypoints;        // 17 by 2
  LimbOmegas omega = StraightOmegas();   // rest omega per limb (fitted or overridden)
  std::array<LimbFit, kNumLimbs> fits;   // what FitLimbOmega said (overridden limbs: measured = false, reason says so)
  std::vector<SubkeyPoint> points;       // #S, limb by limb
  std::vector<std::string> skipped;      // subkeys left out, with the reason

  Eigen::MatrixXd RestPositions() const;  // #S by 2
};

// The rig for a character meshed as V (#V by 2 rest vertices). Errors:
// invalid options or character, V empty or not #V by 2.
absl::StatusOr<SubkeyRig> MakeSubkeyRig(const Character& character, const Eigen::MatrixXd& V,
                                        const SubkeyOptions& options);

// Stateless targets (#S by 2) for a pose (17 by 2) with the limbs' omega this
// frame; params (optional, #S) the spine parameters found. Errors: shapes,
// non-finite key points, a limb bone of zero length (naming the joint).
absl::Status SubkeyTargets(const SubkeyRig& rig, const Eigen::MatrixXd& keypoints, const LimbOmegas& omega,
                           Eigen::MatrixXd* targets, Eigen::VectorXd* params = nullptr);

// The frame-to-frame update (Eq. 12 from the previous frame's state).
// Thread-safety: not thread-safe; one tracker per sequence and thread.
class SubkeyTracker {
 public:
  explicit SubkeyTracker(SubkeyRig rig);

  // Targets for the next frame of the sequence (the first call follows the
  // rest pose). On error the state is unchanged.
  absl::Status Update(const Eigen::MatrixXd& keypoints, const LimbOmegas& omega, Eigen::MatrixXd* targets);
  // Back to the rest pose (a new sequence).
  void Reset();

  const SubkeyRig& rig() const { return rig_; }
  const Eigen::VectorXd& params() const { return params_; }  // #S, the last frame's

 private:
  SubkeyRig rig_;
  Eigen::MatrixXd prev_keypoints_;  // 17 by 2
  LimbOmegas prev_omega_;
  Eigen::VectorXd params_;
};

}  // namespace toonstyle::deform
