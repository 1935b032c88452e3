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
  auto result = service::ImportMotion(*request, import_limits_);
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
  // A client that cancelled mid-upload also ends the read loop: do not
  // track a partial clip for nobody.
  if (auto st = CheckAlive(context, "receiving the clip"); !st.ok()) return ToGrpcStatus(st);
  // Progress as the core reports it (its stage names); at most one message
  // per frame and stage, so a slow client does not stall on many.
  int last_done = -1;
  std::string last_stage;
  auto progress = [&](int done, int total, std::string_view stage) {
    if (!CheckAlive(context, "tracking").ok()) return false;
    if (done == last_done && stage == last_stage) return true;
    last_done = done;
    last_stage = std::string(stage);
    v1::ExtractProgress p;
    p.set_frames_done(done);
    p.set_frames_total(total);
    p.set_stage(std::string(stage));
    return stream->Write(p);
  };
  auto result = extraction.Finish(progress);
  if (!result.ok()) {
    logger_->debug("event=extract_failed message=\"{}\"", std::string(result.status().message()));
    if (auto st = CheckAlive(context, "tracking"); !st.ok()) return ToGrpcStatus(st);
    return ToGrpcStatus(result.status());
  }
  const SkeletonSequence& seq = result->sequence;
  v1::ExtractProgress last;
  last.set_frames_done(seq.num_frames());
  last.set_frames_total(seq.num_frames());
  last.set_stage("done");
  ToProto(seq, last.mutable_sequence());
  int64_t curve_bytes = 0;
  for (const auto& frame : result->curves) {
    for (const Eigen::MatrixXd& c : frame) curve_bytes += static_cast<int64_t>(c.size()) * 8;
  }
  if (curve_bytes > limits_.max_curve_bytes) {
    last.set_curves_omitted(true);
  } else {
    for (const auto& frame : result->curves) {
      v1::FrameCurves* fc = last.add_curves();
      for (const Eigen::MatrixXd& c : frame) {
        v1::Polyline* line = fc->add_curves();
        for (int i = 0; i < c.rows(); ++i) {
          line->add_xy(c(i, 0));
          line->add_xy(c(i, 1));
        }
      }
    }
  }
  if (!stream->Write(last)) {
    return grpc::Status(grpc::StatusCode::CANCELLED, "client went away");
  }
  logger_->info("event=extracted tracker={} frames={} bytes={}", extraction.header().tracker(),
                seq.num_frames(), extraction.bytes_received());
  return grpc::Status::OK;
}

}  // namespace toonstyle::service
