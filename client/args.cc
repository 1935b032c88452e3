#include "client/args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "absl/strings/str_cat.h"

namespace toonstyle::cli {

absl::StatusOr<Args> Args::Parse(const std::vector<std::string>& argv,
                                 const ArgSpec& spec) {
  Args out;
  for (size_t i = 0; i < argv.size(); ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      out.help_ = true;
      continue;
    }
    if (arg == "-o") arg = "--out";
    if (arg.size() < 3 || arg.rfind("--", 0) != 0) {
      out.positional_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::optional<std::string> inline_value;
    if (const size_t eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    if (spec.bool_flags.count(name)) {
      if (inline_value) {
        return absl::InvalidArgumentError(
            absl::StrCat("flag --", name, " takes no value"));
      }
      out.bools_.insert(name);
    } else if (spec.value_flags.count(name)) {
      if (!inline_value) {
        if (i + 1 >= argv.size()) {
          return absl::InvalidArgumentError(
              absl::StrCat("flag --", name, " needs a value"));
        }
        inline_value = argv[++i];
      }
      out.values_[name].push_back(*inline_value);
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown flag --", name, " (see --help)"));
    }
  }
  return out;
}

bool Args::Has(const std::string& flag) const {
  return bools_.count(flag) != 0 || values_.count(flag) != 0;
}

std::optional<std::string> Args::Get(const std::string& flag) const {
  auto it = values_.find(flag);
  if (it == values_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::string Args::GetOr(const std::string& flag, const std::string& def) const {
  auto v = Get(flag);
  return v ? *v : def;
}

std::vector<std::string> Args::GetAll(const std::string& flag) const {
  auto it = values_.find(flag);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

absl::StatusOr<double> Args::GetDouble(const std::string& flag,
                                       double def) const {
  auto v = Get(flag);
  if (!v) return def;
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v->c_str(), &end);
  if (v->empty() || *end != '\0' || errno != 0 || !std::isfinite(d)) {
    return absl::InvalidArgumentError(
        absl::StrCat("flag --", flag, ": '", *v, "' is not a number"));
  }
  return d;
}

absl::StatusOr<long long> Args::GetInt(const std::string& flag,
                                       long long def) const {
  auto v = Get(flag);
  if (!v) return def;
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v->c_str(), &end, 10);
  if (v->empty() || *end != '\0' || errno != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("flag --", flag, ": '", *v, "' is not an integer"));
  }
  return n;
}

}  // namespace toonstyle::cli
