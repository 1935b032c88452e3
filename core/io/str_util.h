// Internal: absl::StrCat that also takes std::string_view.
//
// abseil 20220623 here is built with its own absl::string_view, which
// std::string_view does not convert to; Cat() bridges the two.
// Thread-safety: pure functions.
#pragma once

#include <string>
#include <string_view>

#include "absl/strings/str_cat.h"

namespace toonstyle::io::internal {

template <typename T>
const T& Fix(const T& v) {
  return v;
}
inline absl::string_view Fix(std::string_view v) {
  return absl::string_view(v.data(), v.size());
}
template <typename... Args>
std::string Cat(const Args&... args) {
  return absl::StrCat(Fix(args)...);
}

}  // namespace toonstyle::io::internal
