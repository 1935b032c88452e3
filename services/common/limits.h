// Request checks every service shares at its API edge: names that become
// paths or database keys, and per-request limits (quotas).
//
// Two kinds of "too much", as the services document them:
//   - a value outside its documented range (negative iterations, rank 0, a
//     NaN) is InvalidArgument: the request is wrong anywhere;
//   - a value inside the range but over this server's configured limit
//     (the `--max_*` flags, defaults in each service's limits struct) is
//     ResourceExhausted, naming the limit and its flag, so a client knows
//     what to ask an operator for.
// Both messages start with the request field.
//
// Limit flags are `--name=N` / `--name N` service flags (TakeServiceFlag),
// taken out of argv before ParseServerFlags sees it.
//
// Thread-safety: pure functions, safe from any thread; ConcurrencySlot
// counts on an atomic shared by the calls it bounds.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace toonstyle::service {

// store::ValidateName's rule ([A-Za-z0-9_.-]{1,100}, no leading '.'), as
// InvalidArgument "<field>: <kind> ..." (e.g. CheckName("name", "dataset
// name", "..") gives "name: dataset name '..' must not start with '.'").
absl::Status CheckName(absl::string_view field, absl::string_view kind,
                       absl::string_view name);

// ResourceExhausted "<field>: <value> <what> is over this server's limit of
// <limit> (--<flag>)" when value > limit; OK otherwise.
absl::Status CheckLimit(absl::string_view field, int64_t value, int64_t limit,
                        absl::string_view flag, absl::string_view what = "");

// A limit flag: when `--<name>` is in args it is taken out and parsed into
// *out as an integer in [min, max]; InvalidArgument naming the flag when it
// is not. *out keeps its default when the flag is absent.
absl::Status TakeLimitFlag(std::vector<std::string>& args, const std::string& name,
                           int64_t min, int64_t max, int64_t* out);
absl::Status TakeLimitFlag(std::vector<std::string>& args, const std::string& name,
                           int min, int max, int* out);

// The width and height a PNG or JPEG declares in its header, read without
// decoding (a 100-byte PNG may declare 60000 x 60000 and make a decoder
// allocate 10 GB). InvalidArgument "<field>: ..." for a truncated header;
// ResourceExhausted when a side is over `max_side`, naming `flag` (may be
// empty for a fixed limit). Other formats pass (the decoder judges them;
// their size is checked after decoding).
absl::Status CheckEncodedImageSize(absl::string_view field, absl::string_view bytes,
                                   int max_side, absl::string_view flag);

// One of at most `limit` calls at once (e.g. renders): taken on
// construction when fewer than `limit` are in use, given back on
// destruction. A call that gets none is refused, not queued, so a burst of
// requests cannot pile up work behind the ones running.
class ConcurrencySlot {
 public:
  ConcurrencySlot(std::atomic<int>* in_use, int limit);
  ~ConcurrencySlot();
  ConcurrencySlot(const ConcurrencySlot&) = delete;
  ConcurrencySlot& operator=(const ConcurrencySlot&) = delete;

  // OK when taken; else ResourceExhausted "<field>: <limit> <what> already
  // running, this server's limit (--<flag>); retry later".
  absl::Status status(absl::string_view field, absl::string_view what,
                      absl::string_view flag) const;
  bool acquired() const { return acquired_; }

 private:
  std::atomic<int>* in_use_;
  int limit_;
  bool acquired_ = false;
};

}  // namespace toonstyle::service
