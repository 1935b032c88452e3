// Bridges std::string_view (used by joints.h and our APIs) and
// absl::string_view: Debian's abseil 20220623 is built with its own
// absl::string_view type, so absl::StrCat does not accept std::string_view.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <string_view>

#include "absl/strings/string_view.h"
#include "core/skeleton/joints.h"

namespace toonstyle::internal {

inline absl::string_view ToAbsl(std::string_view s) {
  return absl::string_view(s.data(), s.size());
}
inline std::string_view ToStd(absl::string_view s) {
  return std::string_view(s.data(), s.size());
}
// Name of joint j as absl::string_view, for StrCat/StrFormat messages.
inline absl::string_view JointName(int j) { return ToAbsl(kJointNames[j]); }

}  // namespace toonstyle::internal
