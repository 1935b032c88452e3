// Starting, serving and draining a toonstyle gRPC server.
//
// RunServer is the whole life of a service process after flag parsing:
//   1. enable the standard health service and server reflection;
//   2. bind `options.address` (port 0 = ephemeral), apply message limits;
//   3. mark "" and every registered service SERVING, write the port file;
//   4. wait for SIGTERM/SIGINT (sigwait on a blocked set, so no work runs in
//      a signal handler);
//   5. mark everything NOT_SERVING, BeginShutdown() (deadline.h: long
//      handlers stop at their next CheckAlive with UNAVAILABLE "server
//      shutting down"), run `before_shutdown` (e.g. cancel training jobs),
//      Shutdown(signal time + grace), closing idle connections as soon as
//      no call is in flight, and return OK.
// Lifecycle events are logged at info as key=value pairs.
//
// Thread-safety: call once per process, from the main thread, before any
// other thread is started (the signal mask is inherited by gRPC's threads).
#pragma once

#include <grpcpp/impl/codegen/service_type.h>

#include <functional>
#include <memory>
#include <string>
#include "absl/strings/string_view.h"
#include <vector>

#include "absl/status/status.h"
#include "services/common/server_options.h"

namespace spdlog {
class logger;
}

namespace toonstyle::service {

// A service to register, with its full name for the health service
// (e.g. toonstyle::v1::Extractor::service_full_name()).
struct ServiceRegistration {
  grpc::Service* service = nullptr;  // not owned; must outlive RunServer
  std::string full_name;
};

// Blocks until SIGTERM or SIGINT, then drains and returns OK. Returns an
// error if the address cannot be bound or the port file cannot be written.
absl::Status RunServer(const ServerOptions& options,
                       const std::vector<ServiceRegistration>& services,
                       const std::shared_ptr<spdlog::logger>& logger,
                       absl::string_view name,
                       const std::function<void()>& before_shutdown = nullptr);

// A logger named `name` writing to stderr, pattern
// "<time> level=<l> service=<name> <key=value ...>". Reuses an existing
// logger of that name. Unknown levels fall back to info.
std::shared_ptr<spdlog::logger> MakeServiceLogger(const std::string& name,
                                                  const std::string& level);

// Writes `port` followed by a newline to `path` via a temporary file and
// rename, so that a reader never sees a partial number.
absl::Status WritePortFile(const std::string& path, int port);

}  // namespace toonstyle::service
