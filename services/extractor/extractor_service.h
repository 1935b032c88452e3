// toonstyle.v1.Extractor over gRPC: thin adapters around ImportMotion
// (motion_import.h) and ClipExtraction (clip_extraction.h).
//
// Thread-safety: the service holds only a logger (thread-safe); gRPC may run
// several calls at once, each with its own ClipExtraction.
#pragma once

#include <memory>

#include "services/extractor/clip_extraction.h"
#include "services/extractor/motion_import.h"
#include "toonstyle/v1/extractor.grpc.pb.h"

namespace spdlog {
class logger;
}

namespace toonstyle::service {

class ExtractorService final : public v1::Extractor::Service {
 public:
  ExtractorService(ClipLimits limits, std::shared_ptr<spdlog::logger> logger,
                   ImportLimits import_limits = {})
      : limits_(limits), import_limits_(import_limits), logger_(std::move(logger)) {}

  grpc::Status ImportMotion(grpc::ServerContext* context,
                            const v1::ImportMotionRequest* request,
                            v1::ImportMotionResponse* response) override;

  grpc::Status ExtractClip(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<v1::ExtractProgress, v1::ClipChunk>* stream)
      override;

 private:
  const ClipLimits limits_;
  const ImportLimits import_limits_;
  std::shared_ptr<spdlog::logger> logger_;
};

}  // namespace toonstyle::service
