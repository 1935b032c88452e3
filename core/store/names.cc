// Name validation shared by the model repository and the dataset store.
#include "core/store/names.h"

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/store/strings.h"

namespace toonstyle::store {

absl::Status ValidateName(std::string_view kind_std, std::string_view name_std) {
  const absl::string_view kind = Sv(kind_std);
  const absl::string_view name = Sv(name_std);
  if (name.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(kind, " is empty"));
  }
  if (name.size() > static_cast<size_t>(kMaxNameLength)) {
    return absl::InvalidArgumentError(
        absl::StrCat(kind, " '", name.substr(0, 20), "...' has ", name.size(),
                     " characters, at most ", kMaxNameLength, " allowed"));
  }
  // A leading '.' would let "." / ".." climb out of the root and would
  // collide with the repository's own ".tmp-*" working directories.
  if (name.front() == '.') {
    return absl::InvalidArgumentError(
        absl::StrCat(kind, " '", name, "' must not start with '.'"));
  }
  for (size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                    (c >= '0' && c <= '9') || c == '_' || c == '.' ||
                    c == '-';
    if (!ok) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s '%s' has a forbidden character 0x%02x at position %d "
          "(allowed: A-Z a-z 0-9 _ . -)",
          kind, absl::CHexEscape(name), c, static_cast<int>(i)));
    }
  }
  return absl::OkStatus();
}

}  // namespace toonstyle::store
