// Cancellation checks for long handler loops (rendering, tracking).
//
// A handler that loops over frames calls `CheckAlive(context, "rendering")`
// every frame: it returns UNAVAILABLE "server shutting down" once the
// process got SIGTERM/SIGINT (RunServer calls BeginShutdown before the
// drain, so long work stops at once and the process exits within its grace
// period), CANCELLED when the client went away and DEADLINE_EXCEEDED once
// the call's deadline passed, so a server never keeps working for nobody.
// The core classes take a `std::function<bool()>` made by CancelledFn so
// that they stay free of gRPC types.
//
// Thread-safety: grpc::ServerContext::IsCancelled is safe to call from the
// handler thread; the shutdown flag is one process-wide atomic.
#pragma once

#include <grpcpp/server_context.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <string>

#include "absl/status/status.h"

namespace toonstyle::service {

namespace internal {
inline std::atomic<bool>& ShutdownFlag() {
  static std::atomic<bool> flag{false};
  return flag;
}
}  // namespace internal

// Marks the process as shutting down (RunServer, on SIGTERM/SIGINT); never
// undone.
inline void BeginShutdown() { internal::ShutdownFlag().store(true); }
inline bool ShuttingDown() { return internal::ShutdownFlag().load(); }

// The status of work stopped by the shutdown: UNAVAILABLE (clients retry
// elsewhere), "server shutting down" first, then what was stopped.
inline absl::Status ShutdownStatus(const std::string& what) {
  return absl::UnavailableError(what.empty() ? "server shutting down"
                                             : "server shutting down: " + what);
}

// OK while the call is alive; UNAVAILABLE (shutting down) / CANCELLED /
// DEADLINE_EXCEEDED naming `what`.
inline absl::Status CheckAlive(const grpc::ServerContext* context,
                               const std::string& what) {
  if (ShuttingDown()) return ShutdownStatus("stopped while " + what);
  if (context == nullptr) return absl::OkStatus();
  if (context->deadline() <= std::chrono::system_clock::now()) {
    return absl::DeadlineExceededError("deadline exceeded while " + what);
  }
  if (context->IsCancelled()) {
    return absl::CancelledError("call cancelled by the client while " + what);
  }
  return absl::OkStatus();
}

// A predicate for core code: true once the call is cancelled or past due,
// or the server is shutting down.
inline std::function<bool()> CancelledFn(const grpc::ServerContext* context) {
  return [context] { return !CheckAlive(context, "").ok(); };
}

}  // namespace toonstyle::service
