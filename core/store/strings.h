// Bridges std::string_view (the store's public API) to absl::string_view.
//
// This abseil build (20220623, ABSL_OPTION_USE_STD_STRING_VIEW 0) has its
// own string_view type, which StrCat/StrJoin take but std::string_view does
// not convert to implicitly.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <string_view>

#include "absl/strings/string_view.h"

namespace toonstyle::store {

inline absl::string_view Sv(std::string_view s) { return {s.data(), s.size()}; }
inline std::string_view StdSv(absl::string_view s) { return {s.data(), s.size()}; }

}  // namespace toonstyle::store
