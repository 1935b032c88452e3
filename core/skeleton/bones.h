// Bone-length constraints of postures (template or any space, y up): what
// keeps a synthesized posture a body.
//
// A posture is a row [x^1, y^1, ..., x^17, y^17] (joints.h); bone b
// (b = 1..16) joins joint b to kJointParents[b]. Postures are 2D projections
// of 3D bodies, and an orthographic projection only shortens a bone, so a
// posture of a character with reference bone lengths L is plausible when
// every 2D bone is at most L_b long (foreshortening below L_b is fine).
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <Eigen/Core>

#include "core/skeleton/joints.h"
#include "core/skeleton/unify.h"

namespace toonstyle {

// 2D length of every bone per frame: #frames by 17, column 0 (the root) 0.
Eigen::MatrixXd BoneLengths(const Eigen::MatrixXd& postures);

// Bone vectors e_b = p_b - p_parent(b): #frames by 34, columns 2b, 2b+1 for
// bone b and the root's own position in columns 0, 1 (so the map is
// invertible: PosturesFromBones(BoneVectors(p)) == p).
Eigen::MatrixXd BoneVectors(const Eigen::MatrixXd& postures);
Eigen::MatrixXd PosturesFromBones(const Eigen::MatrixXd& bones);

// The projection onto |e_b| <= max_length[b]: every over-long bone is
// shortened along its own direction and its subtree moves with it (walking
// the tree from the root, so a shortened upper arm carries the forearm);
// bones within their limit keep their vectors exactly. The result is the
// posture nearest to the input, bone by bone, that a body with those bone
// lengths can project to. max_length must pass ValidateProportion. NaN
// entries stay NaN (and their subtree with them).
Eigen::MatrixXd ClampBoneLengths(const Eigen::MatrixXd& postures,
                                 const BodyProportion& max_length);

// Largest ratio |e_b| / reference[b] over the bones of each frame (#frames).
Eigen::VectorXd MaxBoneStretch(const Eigen::MatrixXd& postures,
                               const BodyProportion& reference);

// Joint angles of postures, #frames by 17 radians in (-pi, pi]: column
// kSpine is the absolute angle of the pelvis-spine bone (the trunk's lean,
// counter-clockwise from image +x); every other column b >= 1 is the angle of
// bone b minus that of its reference bone ReferenceBone(b) (the bone ending
// at its parent joint; the pelvis-spine bone for the two bones leaving the
// pelvis); column 0 is 0. A zero-length bone has angle 0. So every column but
// kSpine is unchanged by a rotation of the whole posture, and all of them by
// a change of bone lengths.
Eigen::MatrixXd JointAngles(const Eigen::MatrixXd& postures);

// The reference bone of bone b in JointAngles; -1 for the pelvis-spine bone
// and the root.
int ReferenceBone(int b);

// Postures with the pelvis at the origin from joint angles (#frames by 17,
// as JointAngles) and bone lengths (#frames by 17, as BoneLengths): the
// inverse of JointAngles for bones of non-zero length.
Eigen::MatrixXd PosturesFromJointAngles(const Eigen::MatrixXd& angles,
                                        const Eigen::MatrixXd& lengths);

// Standing height of a body with these bone lengths, as the template's unit
// is defined (unify.h): mean thigh + mean shin + pelvis-spine + spine-thorax
// + thorax-neck + neck-head. 1 for TemplateProportion().
double StandingHeight(const BodyProportion& p);

}  // namespace toonstyle
