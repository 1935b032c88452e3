// How a toonstyle service binary is started: flags and environment turned
// into one ServerOptions struct (the `main` of each service only does this
// and calls RunServer, as in TensorFlow Serving).
//
// Flags (both `--flag value` and `--flag=value`):
//   --address HOST:PORT   listening address (port 0 picks a free port)
//   --max_message_mb N    largest request/response message, MiB
//   --grace_ms N          how long a SIGTERM waits for calls to finish
//   --threads N           bound on gRPC server threads (0 = gRPC default)
//   --port_file PATH      write the bound port there once serving
//   --log_level LEVEL     trace|debug|info|warn|error|off
//   --tls_cert FILE       server certificate chain (PEM); with --tls_key: TLS
//   --tls_key FILE        the certificate's private key (PEM)
//   --tls_client_ca FILE  CA (PEM) of client certificates; set: mTLS
//   --insecure            allow plaintext on a non-loopback address
//   --help                print usage
// Environment: TOONSTYLE_<SERVICE>_ADDRESS (e.g. TOONSTYLE_EXTRACTOR_ADDRESS)
// sets the address unless --address is given.
//
// Thread-safety: plain functions on values; safe from any thread.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include "absl/strings/string_view.h"
#include <vector>

#include "absl/status/statusor.h"

namespace toonstyle::service {

struct ServerOptions {
  // Listening address; port 0 lets the kernel pick one (see port_file).
  std::string address = "127.0.0.1:0";
  // Largest message accepted or sent, bytes (videos are streamed in chunks).
  int max_message_bytes = 64 * 1024 * 1024;
  // Grace period for in-flight calls after SIGTERM/SIGINT, milliseconds.
  int grace_period_ms = 5000;
  // Bound on gRPC's server threads; 0 leaves gRPC's default.
  int threads = 0;
  // If set, the bound port is written here (atomically) once serving.
  std::string port_file;
  // spdlog level name: trace, debug, info, warn, error, off.
  std::string log_level = "info";
  // TLS (services/common/tls.h): certificate chain and key, PEM files; both
  // or neither. With tls_client_ca, clients must present a certificate
  // signed by that CA (mTLS).
  std::string tls_cert;
  std::string tls_key;
  std::string tls_client_ca;
  // Plaintext on a non-loopback address is refused unless this is set.
  bool insecure = false;
};

// True when `address`'s host is loopback (127.0.0.0/8, localhost, ::1).
bool IsLoopbackAddress(absl::string_view address);

// Result of parsing: either options to run with or a request for --help.
struct ParsedServerFlags {
  ServerOptions options;
  bool show_help = false;
};

// Looks up an environment variable; returns nullopt when unset.
using EnvLookup = std::function<std::optional<std::string>(const char*)>;

// The process environment (std::getenv).
EnvLookup ProcessEnv();

// Parses `args` (argv without argv[0]) for the service `service` ("extractor",
// "model", "renderer"), whose default address is 127.0.0.1:<default_port>.
// Precedence: flag, then TOONSTYLE_<SERVICE>_ADDRESS, then the default.
// Unknown flags, missing values and bad numbers are InvalidArgument errors
// naming the flag; so are --tls_cert without --tls_key (or the reverse),
// --tls_client_ca without them, and a non-loopback address without TLS
// unless --insecure is given. The files themselves are read at startup
// (LoadServerCredentials).
absl::StatusOr<ParsedServerFlags> ParseServerFlags(
    absl::string_view service, int default_port,
    const std::vector<std::string>& args, const EnvLookup& env = ProcessEnv());

// Usage text for --help and after a flag error.
std::string ServerUsage(absl::string_view binary, absl::string_view service,
                        int default_port);

// The environment variable that sets a service's address.
std::string AddressEnvVar(absl::string_view service);

// Takes a service's own flag `--name=value` / `--name value` out of args
// (what is left goes to ParseServerFlags); false when absent.
bool TakeServiceFlag(std::vector<std::string>& args, const std::string& name, std::string* value);

// The data directory of the model and renderer services: --data_dir (taken
// out of args), else $TOONSTYLE_DATA_DIR, else ./toonstyle-data;
// InvalidArgument for an empty --data_dir.
absl::StatusOr<std::string> TakeDataDir(std::vector<std::string>& args, const EnvLookup& env = ProcessEnv());

}  // namespace toonstyle::service
