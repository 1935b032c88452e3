// Validation of the names that become file or database keys in the store.
//
// Model names (ModelRepository), matrix names (<name>.npy inside a version)
// and dataset names (DatasetStore) all follow one rule, so a name that works
// in one place works in every place, and none can escape its directory:
// [A-Za-z0-9_.-]{1,100}, not starting with '.'.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <string_view>

#include "absl/status/status.h"

namespace toonstyle::store {

inline constexpr int kMaxNameLength = 100;

// OK when `name` follows the rule above; else InvalidArgument naming `kind`
// (e.g. "model name") and the offending character or length.
absl::Status ValidateName(std::string_view kind, std::string_view name);

}  // namespace toonstyle::store
