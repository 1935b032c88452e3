// The last step of every translation the product serves: the translated
// template postures made a body on the ground (issue 7, "translation that is
// a skeleton by construction").
//
// Whatever a transfer did to the 34 coordinates, PlaceTranslation
//   1. re-poses every frame on the template's bone lengths: a bone longer
//      than its template length is shortened along its direction, its
//      subtree following (ClampBoneLengths, core/skeleton/bones.h); in
//      template space every character's reference lengths are the template's,
//      so the result maps back (W_tgt^-1) onto the target's own bone lengths,
//      and an orthographic projection of a body never shows a longer bone;
//   2. re-fits the root so that the source's foot contacts hold: a foot that
//      is planted in the source stays where it was put down, on the source's
//      ground (KeepContactsRoot, core/skeleton/contacts.h);
//   3. lifts a swinging foot that would drag over the ground (two-bone IK of
//      that leg, KeepFootClearance), keeping the thigh and shin lengths.
// Template space: postures #frames by 34, pelvis-relative, y up, standing
// height 1; root #frames by 2 in the same units (relative positions).
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <Eigen/Core>

namespace toonstyle::style {

struct PlacedClip {
  Eigen::MatrixXd points;  // #frames by 34, every bone <= its template length
  Eigen::MatrixXd root;    // #frames by 2
};

// templ: the translation (#frames by 34; may have a different #frames than
// the source when timing warped it: the source is then resampled onto it).
// source, source_root: the source clip in template space and its root
// (empty: a still root at the origin). fps
// of the output (> 0).
PlacedClip PlaceTranslation(const Eigen::MatrixXd& templ, const Eigen::MatrixXd& source,
                            const Eigen::MatrixXd& source_root, double fps);

}  // namespace toonstyle::style
