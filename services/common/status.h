// The one place where absl::Status becomes grpc::Status.
//
// Every handler returns ToGrpcStatus(core_status); codes map 1:1 (absl and
// gRPC share the numbering of google.rpc.Code) and the message is kept, so a
// client sees the importer's or the model's own words.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <grpcpp/support/status.h>

#include "absl/status/status.h"

namespace toonstyle::service {

// Maps code and message 1:1; OK stays OK.
grpc::Status ToGrpcStatus(const absl::Status& status);

// The reverse, for clients that call gRPC and want absl::Status back.
absl::Status FromGrpcStatus(const grpc::Status& status);

}  // namespace toonstyle::service
