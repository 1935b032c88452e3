// Cancellation checks for long handler loops (rendering, tracking).
//
// A handler that loops over frames calls `CheckAlive(context, "rendering")`
// every frame: it returns CANCELLED when the client went away and
// DEADLINE_EXCEEDED once the call's deadline passed, so a server never keeps
// working for nobody. The core classes take a `std::function<bool()>` made by
// CancelledFn so that they stay free of gRPC types.
//
// Thread-safety: grpc::ServerContext::IsCancelled is safe to call from the
// handler thread; these helpers add no state.
#pragma once

#include <grpcpp/server_context.h>

#include <chrono>
#include <functional>
#include <string>

#include "absl/status/status.h"

namespace toonstyle::service {

// OK while the call is alive; CANCELLED / DEADLINE_EXCEEDED naming `what`.
inline absl::Status CheckAlive(const grpc::ServerContext* context,
                               const std::string& what) {
  if (context == nullptr) return absl::OkStatus();
  if (context->deadline() <= std::chrono::system_clock::now()) {
    return absl::DeadlineExceededError("deadline exceeded while " + what);
  }
  if (context->IsCancelled()) {
    return absl::CancelledError("call cancelled by the client while " + what);
  }
  return absl::OkStatus();
}

// A predicate for core code: true once the call is cancelled or past due.
inline std::function<bool()> CancelledFn(const grpc::ServerContext* context) {
  return [context] { return !CheckAlive(context, "").ok(); };
}

}  // namespace toonstyle::service
