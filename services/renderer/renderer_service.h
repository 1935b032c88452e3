// toonstyle.v1.Renderer over gRPC: a thin adapter around RunRender
// (render_job.h). The handler turns ServerWriter::Write into the chunk sink
// and the call's cancellation/deadline into the cancel predicate.
//
// Thread-safety: the service holds only constant limits and a logger (spdlog
// loggers are thread-safe); gRPC may call Render from many threads at once.
#pragma once

#include <memory>

#include "services/renderer/render_job.h"
#include "toonstyle/v1/renderer.grpc.pb.h"

namespace spdlog {
class logger;
}

namespace toonstyle::service {

class RendererService final : public v1::Renderer::Service {
 public:
  RendererService(RenderLimits limits, std::shared_ptr<spdlog::logger> logger)
      : limits_(limits), logger_(std::move(logger)) {}

  grpc::Status Render(grpc::ServerContext* context,
                      const v1::RenderRequest* request,
                      grpc::ServerWriter<v1::RenderChunk>* writer) override;

 private:
  const RenderLimits limits_;
  std::shared_ptr<spdlog::logger> logger_;
};

}  // namespace toonstyle::service
