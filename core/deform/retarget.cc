// Retargeting onto a drawn character (retarget.h).
#include "core/deform/retarget.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/skeleton/bones.h"
#include "core/skeleton/contacts.h"
#include "core/skeleton/unify.h"

namespace toonstyle::deform {

absl::StatusOr<Eigen::MatrixXd> RetargetToCharacter(const SkeletonSequence& seq, const Character& character,
                                                    const RetargetOptions& options) {
  if (absl::Status s = ValidateSequence(seq); !s.ok()) return s;
  if (absl::Status s = RequireComplete(seq); !s.ok()) return s;
  if (seq.num_frames() == 0) return absl::InvalidArgumentError("sequence has no frames");
  absl::StatusOr<BodyProportion> body = RestProportion(character);
  if (!body.ok()) return body.status();
  const int n = seq.num_frames();
  const double fps = seq.fps > 0 ? seq.fps : 30.0;

  // The sequence in template space (y up, pelvis-relative) and its root in
  // template units (relative to frame 0, y up).
  Eigen::MatrixXd templ, root = Eigen::MatrixXd::Zero(n, 2);
  if (seq.space == CoordinateSpace::kTemplate) {
    templ = seq.points;
  } else {
    absl::StatusOr<BodyProportion> prop = EstimateProportion(seq);
    if (!prop.ok()) return absl::InvalidArgumentError(absl::StrCat("sequence proportion: ", prop.status().message()));
    absl::StatusOr<Unifier> u = Unifier::Create(*prop);
    if (!u.ok()) return u.status();
    absl::StatusOr<UnifiedSequence> t = u->ToTemplate(seq);
    if (!t.ok()) return t.status();
    templ = t->templ.points;
    root = (t->root.rowwise() - t->root.row(0)) / StandingHeight(*prop);
    if (seq.space == CoordinateSpace::kImage) root.col(1) *= -1;
  }

  // The character's bones along the sequence's directions (y up, pixels).
  const Eigen::MatrixXd dirs = BoneVectors(templ);
  Eigen::MatrixXd rest_row(1, kFeatureDim);  // the rest pose as one posture row
  for (int j = 0; j < kNumJoints; ++j) rest_row.block<1, 2>(0, 2 * j) = character.rest.row(j);
  const Eigen::MatrixXd rest_bones = BoneVectors(rest_row);  // y down
  Eigen::MatrixXd bones = Eigen::MatrixXd::Zero(n, kFeatureDim);
  for (int j = 1; j < kNumJoints; ++j) {
    // Direction of the rest bone (y up) for frames whose bone has no direction.
    Eigen::Vector2d last(rest_bones(0, 2 * j), -rest_bones(0, 2 * j + 1));
    last.normalize();
    for (int f = 0; f < n; ++f) {
      Eigen::Vector2d d(dirs(f, 2 * j), dirs(f, 2 * j + 1));
      const double len = d.norm();
      if (len > 1e-9) last = d / len;
      bones(f, 2 * j) = body->bone_length[j] * last.x();
      bones(f, 2 * j + 1) = body->bone_length[j] * last.y();
    }
  }
  const Eigen::MatrixXd posture = PosturesFromBones(bones);  // pelvis at 0
  const double height = StandingHeight(*body);               // pixels

  // Root: in template units, contacts kept, then to pixels (y down).
  Eigen::MatrixXd root_t = root;
  if (options.keep_contacts)
    root_t = KeepContactsRoot(posture / height, templ, root, fps, StandingHeight(TemplateProportion()));
  Eigen::MatrixXd out(n, kFeatureDim);
  for (int f = 0; f < n; ++f) {
    const double px = character.rest(0, 0) + (root_t(f, 0) - root_t(0, 0)) * height;
    const double py = character.rest(0, 1) - (root_t(f, 1) - root_t(0, 1)) * height;
    for (int j = 0; j < kNumJoints; ++j) {
      out(f, 2 * j) = px + posture(f, 2 * j);
      out(f, 2 * j + 1) = py - posture(f, 2 * j + 1);
    }
  }
  // The clip's ground (its lowest ankles, ContactOptions' quantile) on the
  // drawing's ground line.
  const int ankles[2] = {Index(Joint::kRAnkle), Index(Joint::kLAnkle)};
  const double ground_line = std::max(character.rest(ankles[0], 1), character.rest(ankles[1], 1));
  std::vector<double> low(static_cast<size_t>(n));
  for (int f = 0; f < n; ++f) low[f] = std::max(out(f, 2 * ankles[0] + 1), out(f, 2 * ankles[1] + 1));
  const size_t k = std::min(low.size() - 1, static_cast<size_t>((1 - ContactOptions{}.ground_quantile) * low.size()));
  std::nth_element(low.begin(), low.begin() + static_cast<std::ptrdiff_t>(k), low.end());
  const double shift = ground_line - low[k];
  for (int j = 0; j < kNumJoints; ++j) out.col(2 * j + 1).array() += shift;
  return out;
}

}  // namespace toonstyle::deform
