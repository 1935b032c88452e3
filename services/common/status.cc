#include "services/common/status.h"

#include <string>

namespace toonstyle::service {

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  // The numeric values of absl::StatusCode and grpc::StatusCode are both
  // google.rpc.Code, so the cast is the 1:1 mapping; codes outside 1..16
  // cannot come from absl, but guard anyway.
  const int code = static_cast<int>(status.code());
  const auto grpc_code = (code >= 1 && code <= 16)
                             ? static_cast<grpc::StatusCode>(code)
                             : grpc::StatusCode::UNKNOWN;
  return grpc::Status(grpc_code, std::string(status.message()));
}

absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  const int code = static_cast<int>(status.error_code());
  const auto absl_code = (code >= 1 && code <= 16)
                             ? static_cast<absl::StatusCode>(code)
                             : absl::StatusCode::kUnknown;
  return absl::Status(absl_code, status.error_message());
}

}  // namespace toonstyle::service
