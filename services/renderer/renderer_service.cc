#include "services/renderer/renderer_service.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "services/common/deadline.h"
#include "services/common/status.h"

namespace toonstyle::service {

grpc::Status RendererService::Render(
    grpc::ServerContext* context, const v1::RenderRequest* request,
    grpc::ServerWriter<v1::RenderChunk>* writer) {
  const auto start = std::chrono::steady_clock::now();
  long long bytes = 0;
  auto sink = [&](const v1::RenderChunk& chunk) {
    bytes += static_cast<long long>(chunk.data().size());
    return writer->Write(chunk);
  };
  const absl::Status status =
      RunRender(*request, limits_, sink, CancelledFn(context));
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::steady_clock::now() - start)
                      .count();
  if (status.ok()) {
    logger_->info("event=render_done panels={} frames={} bytes={} ms={}",
                  1 + request->panels_size(), request->sequence().num_frames(),
                  bytes, ms);
  } else {
    logger_->debug("event=render_failed code={} message=\"{}\"",
                   absl::StatusCodeToString(status.code()), std::string(status.message()));
  }
  return ToGrpcStatus(status);
}

}  // namespace toonstyle::service
