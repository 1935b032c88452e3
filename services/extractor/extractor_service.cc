#include "services/extractor/extractor_service.h"

#include <spdlog/spdlog.h>

#include "services/common/convert.h"
#include "services/common/deadline.h"
#include "services/common/status.h"
#include "services/extractor/motion_import.h"

namespace toonstyle::service {

grpc::Status ExtractorService::ImportMotion(
    grpc::ServerContext* /*context*/, const v1::ImportMotionRequest* request,
    v1::ImportMotionResponse* response) {
  auto result = service::ImportMotion(*request);
  if (!result.ok()) {
    logger_->debug("event=import_failed file=\"{}\" message=\"{}\"",
                   request->file_name(), std::string(result.status().message()));
    return ToGrpcStatus(result.status());
  }
  *response = std::move(*result);
  logger_->info("event=imported file=\"{}\" format={} frames={}",
                request->file_name(),
                v1::MotionFormat_Name(request->format()),
                response->sequence().num_frames());
  return grpc::Status::OK;
}

grpc::Status ExtractorService::ExtractClip(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::ExtractProgress, v1::ClipChunk>* stream) {
  ClipExtraction extraction(limits_);
  v1::ClipChunk chunk;
  while (stream->Read(&chunk)) {
    if (auto st = CheckAlive(context, "receiving the clip"); !st.ok()) {
      return ToGrpcStatus(st);
    }
    if (auto st = extraction.Accept(chunk); !st.ok()) {
      logger_->debug("event=extract_rejected message=\"{}\"", std::string(st.message()));
      return ToGrpcStatus(st);
    }
  }
  auto progress = [&](int done, int total) {
    if (!CheckAlive(context, "tracking").ok()) return false;
    v1::ExtractProgress p;
    p.set_frames_done(done);
    p.set_frames_total(total);
    p.set_stage("tracking");
    return stream->Write(p);
  };
  auto seq = extraction.Finish(progress);
  if (!seq.ok()) {
    logger_->debug("event=extract_failed message=\"{}\"", std::string(seq.status().message()));
    return ToGrpcStatus(seq.status());
  }
  v1::ExtractProgress last;
  last.set_frames_done(seq->num_frames());
  last.set_frames_total(seq->num_frames());
  last.set_stage("done");
  ToProto(*seq, last.mutable_sequence());
  if (!stream->Write(last)) {
    return grpc::Status(grpc::StatusCode::CANCELLED, "client went away");
  }
  logger_->info("event=extracted tracker={} frames={}",
                extraction.header().tracker(), seq->num_frames());
  return grpc::Status::OK;
}

}  // namespace toonstyle::service
