#include "services/renderer/renderer_service.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "services/common/deadline.h"
#include "services/common/limits.h"
#include "services/common/status.h"

namespace toonstyle::service {

grpc::Status RendererService::Render(
    grpc::ServerContext* context, const v1::RenderRequest* request,
    grpc::ServerWriter<v1::RenderChunk>* writer) {
  const ConcurrencySlot slot(&renders_, limits_.max_renders);
  if (!slot.acquired()) {
    return Done("render", "", slot.status("Render", "renders", "max_renders"));
  }
  const auto start = std::chrono::steady_clock::now();
  long long bytes = 0;
  auto sink = [&](const v1::RenderChunk& chunk) {
    bytes += static_cast<long long>(chunk.data().size());
    return writer->Write(chunk);
  };
  CharacterResolver resolve;
  if (characters_ != nullptr) {
    resolve = [this](const std::string& name) { return characters_->Resolve(name); };
  }
  absl::Status status = RunRender(*request, limits_, sink, CancelledFn(context), resolve);
  if (absl::IsCancelled(status) && ShuttingDown()) {
    status = ShutdownStatus(std::string(status.message()));  // UNAVAILABLE: retry elsewhere
  }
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

namespace {

absl::Status NoStore() {
  return absl::FailedPreconditionError("this renderer was started without a character store");
}

}  // namespace

grpc::Status RendererService::Done(const char* event, const std::string& name,
                                   const absl::Status& status) {
  if (status.ok()) {
    logger_->info("event={} name={}", event, name);
  } else {
    logger_->debug("event={}_failed name={} code={} message=\"{}\"", event, name,
                   absl::StatusCodeToString(status.code()), std::string(status.message()));
  }
  return ToGrpcStatus(status);
}

grpc::Status RendererService::PutCharacter(grpc::ServerContext*,
                                           const v1::PutCharacterRequest* request,
                                           v1::CharacterInfo* response) {
  if (absl::Status st = CheckName("character.name", "character name", request->character().name());
      !st.ok()) {
    return Done("character_put", "", st);
  }
  if (characters_ == nullptr) return ToGrpcStatus(NoStore());
  absl::StatusOr<v1::CharacterInfo> info =
      characters_->Put(request->character(), request->replace());
  if (info.ok()) *response = *std::move(info);
  return Done("character_put", request->character().name(), info.status());
}

grpc::Status RendererService::GetCharacter(grpc::ServerContext*,
                                           const v1::GetCharacterRequest* request,
                                           v1::Character* response) {
  if (absl::Status st = CheckName("name", "character name", request->name()); !st.ok()) {
    return Done("character_get", "", st);
  }
  if (characters_ == nullptr) return ToGrpcStatus(NoStore());
  absl::StatusOr<v1::Character> c = characters_->Get(request->name());
  if (!c.ok()) return Done("character_get", request->name(), c.status());
  *response = *std::move(c);
  return grpc::Status::OK;
}

grpc::Status RendererService::ListCharacters(grpc::ServerContext*,
                                             const v1::ListCharactersRequest*,
                                             v1::ListCharactersResponse* response) {
  if (characters_ == nullptr) return ToGrpcStatus(NoStore());
  absl::StatusOr<v1::ListCharactersResponse> list = characters_->List();
  if (!list.ok()) return Done("character_list", "", list.status());
  *response = *std::move(list);
  return grpc::Status::OK;
}

grpc::Status RendererService::DeleteCharacter(grpc::ServerContext*,
                                              const v1::DeleteCharacterRequest* request,
                                              v1::DeleteCharacterResponse*) {
  if (absl::Status st = CheckName("name", "character name", request->name()); !st.ok()) {
    return Done("character_deleted", "", st);
  }
  if (characters_ == nullptr) return ToGrpcStatus(NoStore());
  return Done("character_deleted", request->name(), characters_->Delete(request->name()));
}

}  // namespace toonstyle::service
