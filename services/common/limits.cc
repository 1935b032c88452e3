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

namespace {

int64_t BigEndian(absl::string_view b, size_t at, int n) {
  uint32_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | static_cast<unsigned char>(b[at + i]);
  return v;
}

// Width and height from a JPEG's first SOF segment; false when not found.
bool JpegSize(absl::string_view b, int64_t* width, int64_t* height) {
  size_t p = 2;
  while (p + 4 <= b.size()) {
    if (static_cast<unsigned char>(b[p]) != 0xFF) return false;
    const int marker = static_cast<unsigned char>(b[p + 1]);
    if (marker == 0xFF) {  // fill byte
      ++p;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {  // no length
      p += 2;
      continue;
    }
    const int64_t length = BigEndian(b, p + 2, 2);
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                     marker != 0xCC;
    if (sof) {
      if (p + 9 > b.size()) return false;
      *height = BigEndian(b, p + 5, 2);
      *width = BigEndian(b, p + 7, 2);
      return true;
    }
    if (marker == 0xD9 || marker == 0xDA || length < 2) return false;  // scan before any SOF
    p += 2 + static_cast<size_t>(length);
  }
  return false;
}

}  // namespace

absl::Status CheckEncodedImageSize(absl::string_view field, absl::string_view bytes,
                                   int max_side, absl::string_view flag) {
  int64_t width = 0, height = 0;
  static constexpr absl::string_view kPng("\x89PNG\r\n\x1a\n", 8);
  if (bytes.substr(0, 8) == kPng) {
    if (bytes.size() < 24 || bytes.substr(12, 4) != "IHDR") {
      return absl::InvalidArgumentError(absl::StrCat(field, ": truncated PNG header"));
    }
    width = BigEndian(bytes, 16, 4);
    height = BigEndian(bytes, 20, 4);
  } else if (bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0xFF &&
             static_cast<unsigned char>(bytes[1]) == 0xD8) {
    if (!JpegSize(bytes, &width, &height)) {
      return absl::InvalidArgumentError(absl::StrCat(field, ": JPEG without a frame header"));
    }
  } else {
    return absl::OkStatus();
  }
  if (width > max_side || height > max_side) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%s: a %d x %d image is over %s limit of %d pixels a side%s", field, width, height,
        flag.empty() ? "the" : "this server's", max_side,
        flag.empty() ? std::string() : absl::StrCat(" (--", flag, ")")));
  }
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
