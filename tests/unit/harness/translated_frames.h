// Test helper shared by the harness tests: the postures of a translation.
#pragma once

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/harness/rivals.h"

namespace toonstyle::harness {

inline absl::StatusOr<Eigen::MatrixXd> Frames(absl::StatusOr<TranslatedClip> t) {
  if (!t.ok()) return t.status();
  return std::move(t->frames);
}

}  // namespace toonstyle::harness
