// Command-line parsing for the `toonstyle` client: positional arguments and
// `--name value` / `--name=value` options (repeatable), `--flag` booleans,
// `-o` as an alias of `--out`. Plain C++, no dependency.
//
// Thread-safety: a plain value type.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace toonstyle::cli {

struct ArgSpec {
  std::set<std::string> value_flags;  // take a value, may repeat
  std::set<std::string> bool_flags;   // no value
};

class Args {
 public:
  // --help / -h anywhere sets help(). Unknown flags and missing values are
  // InvalidArgument naming the flag.
  static absl::StatusOr<Args> Parse(const std::vector<std::string>& argv,
                                    const ArgSpec& spec);

  const std::vector<std::string>& positional() const { return positional_; }
  bool help() const { return help_; }
  bool Has(const std::string& flag) const;
  // Last value given for a flag.
  std::optional<std::string> Get(const std::string& flag) const;
  std::string GetOr(const std::string& flag, const std::string& def) const;
  std::vector<std::string> GetAll(const std::string& flag) const;
  // Numbers, with InvalidArgument naming the flag on a bad value.
  absl::StatusOr<double> GetDouble(const std::string& flag, double def) const;
  absl::StatusOr<long long> GetInt(const std::string& flag, long long def) const;

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::vector<std::string>> values_;
  std::set<std::string> bools_;
  bool help_ = false;
};

}  // namespace toonstyle::cli
