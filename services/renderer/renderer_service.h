// toonstyle.v1.Renderer over gRPC: a thin adapter around RunRender
// (render_job.h) and the stored characters (character_library.h). Render
// turns ServerWriter::Write into the chunk sink, the call's
// cancellation/deadline into the cancel predicate, and resolves
// character_name through the library; the character RPCs call the library
// and map its status (ToGrpcStatus).
//
// Thread-safety: the service holds constant limits, a logger (spdlog loggers
// are thread-safe) and a CharacterLibrary (thread-safe); gRPC may call every
// method from many threads at once.
#pragma once

#include <atomic>
#include <memory>

#include "services/renderer/character_library.h"
#include "services/renderer/render_job.h"
#include "toonstyle/v1/renderer.grpc.pb.h"

namespace spdlog {
class logger;
}

namespace toonstyle::service {

class RendererService final : public v1::Renderer::Service {
 public:
  // Without a library (null) the character RPCs and Render by
  // character_name are FAILED_PRECONDITION. `characters` must outlive the
  // service.
  RendererService(RenderLimits limits, std::shared_ptr<spdlog::logger> logger,
                  CharacterLibrary* characters = nullptr)
      : limits_(limits), logger_(std::move(logger)), characters_(characters) {}

  grpc::Status Render(grpc::ServerContext* context,
                      const v1::RenderRequest* request,
                      grpc::ServerWriter<v1::RenderChunk>* writer) override;
  grpc::Status PutCharacter(grpc::ServerContext* context, const v1::PutCharacterRequest* request,
                            v1::CharacterInfo* response) override;
  grpc::Status GetCharacter(grpc::ServerContext* context, const v1::GetCharacterRequest* request,
                            v1::Character* response) override;
  grpc::Status ListCharacters(grpc::ServerContext* context,
                              const v1::ListCharactersRequest* request,
                              v1::ListCharactersResponse* response) override;
  grpc::Status DeleteCharacter(grpc::ServerContext* context,
                               const v1::DeleteCharacterRequest* request,
                               v1::DeleteCharacterResponse* response) override;

 private:
  // The status of a character call, logged like Render's.
  grpc::Status Done(const char* event, const std::string& name, const absl::Status& status);

  const RenderLimits limits_;
  std::shared_ptr<spdlog::logger> logger_;
  CharacterLibrary* const characters_;  // may be null; not owned
  std::atomic<int> renders_{0};  // running Render calls (limits_.max_renders)
};

}  // namespace toonstyle::service
