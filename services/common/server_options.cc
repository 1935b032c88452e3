#include "services/common/server_options.h"

#include <cctype>
#include <charconv>
#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "absl/strings/match.h"
#include "absl/strings/str_format.h"

namespace toonstyle::service {
namespace {

constexpr absl::string_view kLevels[] = {"trace", "debug", "info",
                                        "warn",  "error", "off"};

absl::StatusOr<int> ParseInt(absl::string_view flag, absl::string_view value,
                             int min, int max) {
  int out = 0;
  const char* end = value.data() + value.size();
  auto [ptr, ec] = std::from_chars(value.data(), end, out);
  if (value.empty() || ec != std::errc() || ptr != end) {
    return absl::InvalidArgumentError(
        absl::StrCat("flag --", flag, ": '", value, "' is not an integer"));
  }
  if (out < min || out > max) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "flag --%s: %d is out of range [%d, %d]", flag, out, min, max));
  }
  return out;
}

// HOST:PORT with a non-empty host and a port in 0..65535.
absl::Status CheckAddress(absl::string_view source, absl::string_view address) {
  const size_t colon = address.rfind(':');
  if (colon == absl::string_view::npos || colon == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        source, ": address '", address, "' is not of the form HOST:PORT"));
  }
  auto port = ParseInt("address", address.substr(colon + 1), 0, 65535);
  if (!port.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        source, ": address '", address, "' has a bad port (0..65535)"));
  }
  return absl::OkStatus();
}

}  // namespace

EnvLookup ProcessEnv() {
  return [](const char* name) -> std::optional<std::string> {
    const char* v = std::getenv(name);
    if (v == nullptr) return std::nullopt;
    return std::string(v);
  };
}

std::string AddressEnvVar(absl::string_view service) {
  std::string var = "TOONSTYLE_";
  for (char c : service) {
    var.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  }
  return var + "_ADDRESS";
}

absl::StatusOr<ParsedServerFlags> ParseServerFlags(
    absl::string_view service, int default_port,
    const std::vector<std::string>& args, const EnvLookup& env) {
  ParsedServerFlags parsed;
  ServerOptions& o = parsed.options;
  o.address = absl::StrCat("127.0.0.1:", default_port);
  const std::string env_var = AddressEnvVar(service);
  if (env) {
    if (auto from_env = env(env_var.c_str()); from_env && !from_env->empty()) {
      if (auto s = CheckAddress(env_var, *from_env); !s.ok()) return s;
      o.address = *from_env;
    }
  }
  for (size_t i = 0; i < args.size(); ++i) {
    absl::string_view arg = args[i];
    if (arg == "--help" || arg == "-h") {
      parsed.show_help = true;
      return parsed;
    }
    if (arg.substr(0, 2) != "--") {
      return absl::InvalidArgumentError(
          absl::StrCat("unexpected argument '", arg, "' (flags start with --)"));
    }
    std::string name(arg.substr(2));
    std::string value;
    if (name == "insecure") {  // the only flag without a value
      o.insecure = true;
      continue;
    }
    if (name.rfind("insecure=", 0) == 0) {
      return absl::InvalidArgumentError("flag --insecure takes no value");
    }
    static constexpr absl::string_view kFlags[] = {
        "address", "max_message_mb", "grace_ms", "threads", "port_file",
        "log_level", "tls_cert", "tls_key", "tls_client_ca"};
    const std::string bare = name.substr(0, name.find('='));
    bool known = false;
    for (auto f : kFlags) known = known || f == bare;
    if (!known) {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown flag --", bare, " (see --help)"));
    }
    if (const size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else {
      if (i + 1 >= args.size()) {
        return absl::InvalidArgumentError(
            absl::StrCat("flag --", name, " needs a value"));
      }
      value = args[++i];
    }
    if (name == "address") {
      if (auto s = CheckAddress("flag --address", value); !s.ok()) return s;
      o.address = value;
    } else if (name == "max_message_mb") {
      auto mb = ParseInt(name, value, 1, 1024);
      if (!mb.ok()) return mb.status();
      o.max_message_bytes = *mb * 1024 * 1024;
    } else if (name == "grace_ms") {
      auto ms = ParseInt(name, value, 0, 3'600'000);
      if (!ms.ok()) return ms.status();
      o.grace_period_ms = *ms;
    } else if (name == "threads") {
      auto n = ParseInt(name, value, 0, 1024);
      if (!n.ok()) return n.status();
      o.threads = *n;
    } else if (name == "port_file") {
      if (value.empty()) {
        return absl::InvalidArgumentError("flag --port_file: empty path");
      }
      o.port_file = value;
    } else if (name == "log_level") {
      bool level_ok = false;
      for (auto l : kLevels) level_ok = level_ok || l == value;
      if (!level_ok) {
        return absl::InvalidArgumentError(absl::StrCat(
            "flag --log_level: '", value,
            "' is not one of trace, debug, info, warn, error, off"));
      }
      o.log_level = value;
    } else if (name == "tls_cert" || name == "tls_key" || name == "tls_client_ca") {
      if (value.empty()) {
        return absl::InvalidArgumentError(absl::StrCat("flag --", name, ": empty path"));
      }
      (name == "tls_cert" ? o.tls_cert : name == "tls_key" ? o.tls_key : o.tls_client_ca) =
          value;
    } else {
      return absl::InvalidArgumentError(absl::StrCat(
          "unknown flag --", name, " (see --help)"));
    }
  }
  if (o.tls_cert.empty() != o.tls_key.empty()) {
    return absl::InvalidArgumentError(
        o.tls_cert.empty() ? "flag --tls_key needs --tls_cert (the certificate it belongs to)"
                           : "flag --tls_cert needs --tls_key (its private key)");
  }
  if (!o.tls_client_ca.empty() && o.tls_cert.empty()) {
    return absl::InvalidArgumentError(
        "flag --tls_client_ca needs --tls_cert and --tls_key (mTLS is TLS first)");
  }
  if (o.tls_cert.empty() && !o.insecure && !IsLoopbackAddress(o.address)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "address '", o.address,
        "' is not loopback: refusing plaintext; give --tls_cert and --tls_key, "
        "or --insecure to serve without TLS anyway"));
  }
  return parsed;
}

bool IsLoopbackAddress(absl::string_view address) {
  absl::string_view host = address.substr(0, address.rfind(':'));
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (absl::StartsWith(host, "ipv4:")) host.remove_prefix(5);
  if (absl::StartsWith(host, "ipv6:")) host.remove_prefix(5);
  return host == "localhost" || host == "::1" || absl::StartsWith(host, "127.");
}

std::string ServerUsage(absl::string_view binary, absl::string_view service,
                        int default_port) {
  return absl::StrFormat(
      "usage: %s [flags]\n"
      "  --address HOST:PORT   listening address (default 127.0.0.1:%d;\n"
      "                        env %s); port 0 picks a free port\n"
      "  --max_message_mb N    largest message in MiB (default 64)\n"
      "  --grace_ms N          drain time after SIGTERM/SIGINT (default 5000)\n"
      "  --threads N           bound on server threads (default: gRPC's)\n"
      "  --port_file PATH      write the bound port there once serving\n"
      "  --log_level LEVEL     trace|debug|info|warn|error|off (default info)\n"
      "  --tls_cert FILE       server certificate chain, PEM (with --tls_key: TLS)\n"
      "  --tls_key FILE        the certificate's private key, PEM\n"
      "  --tls_client_ca FILE  CA of client certificates, PEM: clients must\n"
      "                        present one it signed (mTLS)\n"
      "  --insecure            serve plaintext on a non-loopback address\n"
      "                        (refused without it; loopback is plaintext unless\n"
      "                        --tls_cert is given)\n"
      "  --help                this text\n",
      binary, default_port, AddressEnvVar(service));
}

bool TakeServiceFlag(std::vector<std::string>& args, const std::string& name, std::string* value) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--" + name + "=", 0) == 0) {
      *value = a.substr(name.size() + 3);
      args.erase(args.begin() + static_cast<long>(i));
      return true;
    }
    if (a == "--" + name && i + 1 < args.size()) {
      *value = args[i + 1];
      args.erase(args.begin() + static_cast<long>(i), args.begin() + static_cast<long>(i) + 2);
      return true;
    }
  }
  return false;
}

absl::StatusOr<std::string> TakeDataDir(std::vector<std::string>& args, const EnvLookup& env) {
  std::string dir = "toonstyle-data";
  if (std::optional<std::string> e = env("TOONSTYLE_DATA_DIR"); e && !e->empty()) dir = *e;
  std::string value;
  if (TakeServiceFlag(args, "data_dir", &value)) {
    if (value.empty()) return absl::InvalidArgumentError("--data_dir: empty path");
    dir = value;
  }
  return dir;
}

}  // namespace toonstyle::service
