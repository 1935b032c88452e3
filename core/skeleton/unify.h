// Body-proportion unification, nnsf.md section 1, Eq. (4): X = W_char P.
//
// W_char removes one character's proportions: take the bone vectors
// e_b = p_child - p_parent of a pelvis-relative posture, scale each by
// L_template(b) / L_char(b), and sum them back from the root. In matrix form
// W_char = A S A^-1, with A^-1 (#34 by 34) turning positions into bone vectors
// (the root's "bone" is its own position), S diagonal (1 for the root, the
// ratio for both coordinates of every bone) and A summing bones down the tree.
// L_char is a reference length per bone (not the per-frame length), so
// foreshortening in 2D survives unification. W_char is linear and invertible;
// W_char^-1 = A S^-1 A^-1 maps synthesized template postures back into any
// character's proportions (style translation, nnsf.md section 5).
//
// Template space (CoordinateSpace::kTemplate): y up, pelvis at the origin,
// TemplateProportion() bone lengths (standing height 1).
//
// Thread-safety: BodyProportion and UnifiedSequence are plain values. A
// Unifier is immutable after Create; its const methods are safe to call from
// several threads at once.
#pragma once

#include <Eigen/Core>
#include <array>
#include <nlohmann/json.hpp>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/skeleton/joints.h"
#include "core/skeleton/sequence.h"

namespace toonstyle {

// Reference bone lengths of one character, in its own unit (px, cm, ...).
struct BodyProportion {
  // [j] = length of the bone joint j -> kJointParents[j]; [0] unused (0).
  std::array<double, kNumJoints> bone_length{};
};

// OkStatus when bones 1..16 are finite and > 0; the message names the bone.
absl::Status ValidateProportion(const BodyProportion& p);

// The fixed template: approximate Human3.6M mean bone lengths (mm: hip 133,
// thigh 443, shin 454, pelvis-spine 233, spine-thorax 257, thorax-neck 121,
// neck-head 115, thorax-shoulder 151, upper arm 279, forearm 252), divided by
// the standing height thigh + shin + pelvis-spine + spine-thorax + thorax-neck
// + neck-head (head top above the ankles with legs and trunk straight) = 1.
// If kJointParents hangs the head off the thorax, that bone is neck + head.
BodyProportion TemplateProportion();

// Options for EstimateProportion.
struct ProportionOptions {
  // Nearest-rank percentile of the per-frame 2D bone length taken as the
  // un-foreshortened reference (1.0 = the maximum, which outliers dominate).
  double percentile = 0.9;
  // A reference below this fraction of the longest bone counts as ~0 (error).
  double min_relative_length = 1e-6;
};

// Reference length per bone: the options.percentile (nearest rank, so it is
// the length on an actual frame) of the 2D length over frames where both ends
// are present. Error when a bone is never observed or its length is ~0.
absl::StatusOr<BodyProportion> EstimateProportion(const SkeletonSequence& seq);
absl::StatusOr<BodyProportion> EstimateProportion(
    const SkeletonSequence& seq, const ProportionOptions& options);

// Bone lengths of one rest pose (frame `frame` of seq); every joint required.
absl::StatusOr<BodyProportion> ProportionFromPose(const SkeletonSequence& seq,
                                                  int frame);

// {"bone_length": {"r_hip": 0.08, ...}} with the 16 non-root joints by name
// (for a model's meta.json). The reader requires all 16, finite and > 0.
nlohmann::json BodyProportionToJson(const BodyProportion& p);
absl::StatusOr<BodyProportion> BodyProportionFromJson(const nlohmann::json& j);

// A sequence in template space plus what is needed to map it back.
struct UnifiedSequence {
  SkeletonSequence templ;  // space kTemplate, unit "template"
  Eigen::MatrixXd root;    // #frames by 2, pelvis in the original space (NaN
                           // when the pelvis is missing)
  CoordinateSpace original_space = CoordinateSpace::kWorld;
  std::string original_unit;
  int image_width = 0, image_height = 0;
};

class Unifier {
 public:
  // Both proportions must pass ValidateProportion.
  static absl::StatusOr<Unifier> Create(
      const BodyProportion& character,
      const BodyProportion& templ = TemplateProportion());

  // W_char (34 by 34), acting on column postures [x1, y1, ..., x17, y17]^T
  // that are pelvis-relative and y up; W_char^-1.
  Eigen::MatrixXd Matrix() const { return w_; }
  Eigen::MatrixXd InverseMatrix() const { return w_inv_; }
  const BodyProportion& character() const { return character_; }
  const BodyProportion& templ() const { return templ_; }

  // Eq. (4) on rows of y-up postures (#frames by 34), walking the tree so that
  // a NaN point only makes its own subtree NaN (a dense product would spread
  // it over the whole row). Equal to (W_char X^T)^T on complete rows.
  Eigen::MatrixXd Apply(const Eigen::MatrixXd& postures) const;
  // The inverse map, same conventions.
  Eigen::MatrixXd ApplyInverse(const Eigen::MatrixXd& template_postures) const;

  // World/image -> template: subtract the pelvis per frame, flip y in kImage
  // space, apply W_char. Missing points and their descendants become NaN with
  // confidence 0; a frame without pelvis is all NaN. Input must be valid and
  // not already in template space.
  absl::StatusOr<UnifiedSequence> ToTemplate(const SkeletonSequence& seq) const;

  // The inverse: W_char^-1, flip y back for image space, re-add the root.
  // Returns the sequence in the original space with the original metadata.
  absl::StatusOr<SkeletonSequence> FromTemplate(
      const UnifiedSequence& unified) const;

  // Like FromTemplate for raw template postures (#frames by 34, e.g. NNSF
  // output) and a root trajectory (#frames by 2) in `space` (kWorld or
  // kImage), typically the source clip's root in a translation. Confidence is
  // 1 where a point is finite; metadata other than space is left default.
  absl::StatusOr<SkeletonSequence> FromTemplatePoints(
      const Eigen::MatrixXd& template_points, const Eigen::MatrixXd& root,
      CoordinateSpace space) const;

 private:
  Unifier() = default;

  BodyProportion character_, templ_;
  std::array<double, kNumJoints> scale_{};  // L_template / L_char, [0] = 1
  Eigen::MatrixXd w_, w_inv_;
};

}  // namespace toonstyle
