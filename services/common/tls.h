// Server credentials from the TLS flags of ServerOptions: plaintext when no
// certificate is given, TLS with --tls_cert/--tls_key, and mTLS (client
// certificates required and verified) with --tls_client_ca as well.
//
// The files are read and checked here, before the server binds, so that a
// missing, unreadable or non-PEM file, or a key that is not the
// certificate's, is an error naming the file rather than a server that
// fails to start (gRPC only says it cannot listen) or fails every handshake.
//
// Thread-safety: a plain function; safe from any thread.
#pragma once

#include <grpcpp/security/server_credentials.h>

#include <memory>

#include "absl/status/statusor.h"
#include "services/common/server_options.h"

namespace toonstyle::service {

// InvalidArgument naming the flag and the file when a file cannot be read,
// holds no PEM certificate (or key), or the key does not match.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> LoadServerCredentials(
    const ServerOptions& options);

}  // namespace toonstyle::service
