// Bone-angle judges of a translation (evaluation.md "Judges that a
// translation method cannot write"): scale-free comparisons of postures by
// their joint angles, so neither body proportions nor a clip's per-coordinate
// statistics decide them.
//
// A posture row is [x^1, y^1, ..., x^17, y^17] (core/skeleton/joints.h). Its
// 15 relative angles are the joint angles of core/skeleton/bones.h without
// the trunk's absolute angle: each bone's 2D direction minus that of its
// reference bone (the bone ending at its parent joint: the thigh against the
// pelvis-hip bone, the forearm against the upper arm, ...; the pelvis-spine
// bone for the two pelvis-hip bones). So a rigid rotation of a whole clip leaves every
// relative angle unchanged, and so does any change of bone lengths.
//
// AngleFeatures writes each relative angle as a unit vector (cos, sin): a
// #frames by 30 "clip" of 15 point pairs whose per-pair Euclidean distance is
// the chord 2 sin(|d|/2) of the angle difference d, so motion::Dtw aligns
// clips by their angles with its usual frame cost.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"

namespace toonstyle::eval {

inline constexpr int kNumRelativeAngles = 15;

// #frames by 15 relative angles in radians, in (-pi, pi]. A bone of zero
// length has angle 0.
Eigen::MatrixXd RelativeAngles(const Eigen::MatrixXd& postures);

// #frames by 30: (cos, sin) of every relative angle.
Eigen::MatrixXd AngleFeatures(const Eigen::MatrixXd& postures);

struct AngleComparison {
  double dtw_cost = 0;   // mean chord cost along the DTW path (motion::Dtw)
  double error_deg = 0;  // mean |angle difference| in degrees along that path
};

// DTW of a against b on AngleFeatures (both #frames by 34 postures, or
// already AngleFeatures when `features` is true), then the mean absolute
// relative-angle difference along the path. Errors as motion::Dtw.
absl::StatusOr<AngleComparison> CompareAngles(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                              bool features = false);

// Retrieval: where a query ranks a target among candidate groups.
// costs[g] = the DTW costs of the query against every clip of group g (a
// group may be empty: it is skipped). The group's cost is its smallest; the
// rank is 1 + the number of other groups whose cost is smaller than or equal
// to the target's (ties count against the target, so a query equally far
// from everything is not "retrieved"). Returns 0 when the target group is
// empty.
int RetrievalRank(const std::vector<std::vector<double>>& costs, int target);

}  // namespace toonstyle::eval
