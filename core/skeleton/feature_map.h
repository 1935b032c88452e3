// The fixed non-negative affine map from template coordinates to NNSF
// features (nnsf.md section 1, last bullet): NNSF (Eq. 5-7) needs X >= 0, so
// unified postures are shifted into a positive box. The map is the same for
// every character and is stored with the model (ToJson/FromJson).
//
//   feature = scale * (p + offset),  required to lie in [0, max_value].
//
// Defaults: template postures are pelvis-relative with standing height 1; no
// joint of a human-proportioned body is farther than ~0.75 from the pelvis
// (wrist with the arm stretched up), so p in [-1.5, 1.5] leaves a 2x margin.
// A value outside the box is reported as an error naming frame and joint,
// never clamped: it means the input was not unified or not human-like.
//
// Thread-safety: a plain value type and pure functions; safe from any thread.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"

namespace toonstyle {

struct FeatureMap {
  double offset = 1.5;     // added to every template coordinate first
  double scale = 1.0;      // then multiplied by this (> 0)
  double max_value = 3.0;  // features must lie in [0, max_value]

  // OkStatus when all fields are finite, scale > 0 and max_value > 0.
  absl::Status Validate() const;
  // {"offset": .., "scale": .., "max_value": ..}
  nlohmann::json ToJson() const;
  // Requires all three numeric fields and a valid map.
  static absl::StatusOr<FeatureMap> FromJson(const nlohmann::json& j);
};

// Template postures -> features, #frames by 34, every entry in
// [0, map.max_value]. `templ` must be a valid kTemplate sequence; a missing
// point or a value outside the box is an error naming frame, joint and axis.
absl::StatusOr<Eigen::MatrixXd> ToFeatures(const FeatureMap& map,
                                           const SkeletonSequence& templ);

// Features (#frames by 34) -> template coordinates, p = feature/scale - offset.
// No range check: synthesized features may legitimately leave the box.
Eigen::MatrixXd FromFeatures(const FeatureMap& map,
                             const Eigen::MatrixXd& features);

}  // namespace toonstyle
