#include "services/common/limits.h"

#include <charconv>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/store/names.h"
#include "services/common/server_options.h"

namespace toonstyle::service {

absl::Status CheckName(absl::string_view field, absl::string_view kind,
                       absl::string_view name) {
  absl::Status st = store::ValidateName(std::string_view(kind.data(), kind.size()),
                                        std::string_view(name.data(), name.size()));
  if (st.ok()) return st;
  return absl::InvalidArgumentError(absl::StrCat(field, ": ", st.message()));
}

absl::Status CheckLimit(absl::string_view field, int64_t value, int64_t limit,
                        absl::string_view flag, absl::string_view what) {
  if (value <= limit) return absl::OkStatus();
  return absl::ResourceExhaustedError(
      absl::StrCat(field, ": ", value, what.empty() ? "" : " ", what,
                   " is over this server's limit of ", limit, " (--", flag, ")"));
}

absl::Status TakeLimitFlag(std::vector<std::string>& args, const std::string& name,
                           int64_t min, int64_t max, int64_t* out) {
  std::string value;
  if (!TakeServiceFlag(args, name, &value)) return absl::OkStatus();
  int64_t v = 0;
  const char* end = value.data() + value.size();
  auto [ptr, ec] = std::from_chars(value.data(), end, v);
  if (value.empty() || ec != std::errc() || ptr != end || v < min || v > max) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "flag --%s: '%s' is not an integer in [%d, %d]", name, value, min, max));
  }
  *out = v;
  return absl::OkStatus();
}

absl::Status TakeLimitFlag(std::vector<std::string>& args, const std::string& name,
                           int min, int max, int* out) {
  int64_t v = *out;
  if (absl::Status st = TakeLimitFlag(args, name, int64_t{min}, int64_t{max}, &v); !st.ok()) {
    return st;
  }
  *out = static_cast<int>(v);
  return absl::OkStatus();
}

ConcurrencySlot::ConcurrencySlot(std::atomic<int>* in_use, int limit)
    : in_use_(in_use), limit_(limit) {
  int n = in_use_->load();
  while (n < limit_) {
    if (in_use_->compare_exchange_weak(n, n + 1)) {
      acquired_ = true;
      break;
    }
  }
}

ConcurrencySlot::~ConcurrencySlot() {
  if (acquired_) in_use_->fetch_sub(1);
}

absl::Status ConcurrencySlot::status(absl::string_view field, absl::string_view what,
                                     absl::string_view flag) const {
  if (acquired_) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat(field, ": ", limit_, " ", what,
                                                   " already running, this server's limit (--",
                                                   flag, "); retry later"));
}

}  // namespace toonstyle::service
