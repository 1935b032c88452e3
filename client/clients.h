// Thin wrappers around the three services' stubs, one class per service:
// each call sets the deadline, and turns grpc::Status into absl::Status with
// the service and address in the message ("model service at
// 127.0.0.1:50052: ..."), so that commands print one clear line on failure.
//
// Thread-safety: a wrapper may be used from several threads (gRPC stubs
// are thread-safe); CancelHandle is thread-safe, meant for a signal thread.
#pragma once

#include <grpcpp/channel.h>
#include <grpcpp/client_context.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "toonstyle/v1/extractor.grpc.pb.h"
#include "toonstyle/v1/model.grpc.pb.h"
#include "toonstyle/v1/renderer.grpc.pb.h"

namespace toonstyle::cli {

// How the channels are secured: plaintext when `credentials` is null, else
// TLS (SslCredentials from --tls_ca, plus a client certificate for mTLS).
struct ChannelSecurity {
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  std::string server_name;  // --tls_server_name: the name the cert must hold
};

// --tls_ca/--tls_cert/--tls_key/--tls_server_name turned into
// ChannelSecurity; InvalidArgument naming the flag and file when a file
// cannot be read, --tls_cert/--tls_key come alone, or any comes without
// --tls_ca. All empty: plaintext.
absl::StatusOr<ChannelSecurity> LoadChannelSecurity(const std::string& ca_file,
                                                    const std::string& cert_file,
                                                    const std::string& key_file,
                                                    const std::string& server_name);

// A channel to `address` secured as `security` says (message limits set).
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address,
                                           const ChannelSecurity& security,
                                           grpc::ChannelArguments args = {});

// Where the services are and how long a call may take.
struct Endpoints {
  std::string extractor = "127.0.0.1:50051";  // --extractor / TOONSTYLE_EXTRACTOR
  std::string model = "127.0.0.1:50052";      // --model / TOONSTYLE_MODEL
  std::string renderer = "127.0.0.1:50053";   // --renderer / TOONSTYLE_RENDERER
  double timeout_s = 300;                     // --timeout, per call
  ChannelSecurity security;                   // --tls_* (plaintext if unset)
};

// Lets another thread cancel a running streaming call.
class CancelHandle {
 public:
  void Bind(grpc::ClientContext* context);
  void Unbind();
  void Cancel();
  bool cancelled() const;

 private:
  mutable std::mutex mu_;
  grpc::ClientContext* context_ = nullptr;
  bool cancelled_ = false;
};

class ExtractorClient {
 public:
  ExtractorClient(const std::string& address, double timeout_s, const ChannelSecurity& security);
  absl::StatusOr<v1::ImportMotionResponse> ImportMotion(
      const v1::ImportMotionRequest& request);
  // Streams the chunks `next_chunk` fills (it returns false after the last,
  // or sets *error to stop with that error), calling `on_progress` for every
  // progress message; returns the last message (the sequence). The deadline
  // is the client's timeout; `cancel` (may be null) cancels from another
  // thread (then CancelledError).
  absl::StatusOr<v1::ExtractProgress> ExtractClip(
      const std::function<bool(v1::ClipChunk* chunk, absl::Status* error)>& next_chunk,
      const std::function<void(const v1::ExtractProgress&)>& on_progress,
      CancelHandle* cancel = nullptr);

 private:
  std::string address_;
  double timeout_s_;
  std::unique_ptr<v1::Extractor::Stub> stub_;
};

class ModelClient {
 public:
  ModelClient(const std::string& address, double timeout_s, const ChannelSecurity& security);
  absl::StatusOr<v1::Dataset> CreateDataset(const std::string& name);
  absl::StatusOr<v1::AddSequencesResponse> AddSequences(
      const v1::AddSequencesRequest& request);
  absl::StatusOr<v1::ListDatasetsResponse> ListDatasets();
  absl::StatusOr<v1::GetDatasetResponse> GetDataset(const std::string& name);
  absl::Status DeleteDataset(const std::string& name);
  absl::StatusOr<v1::Job> StartTraining(const v1::TrainRequest& request);
  // Streams events until the job ends (or `on_event` returns false, or the
  // handle cancels: then CancelledError). No deadline: training may be long.
  absl::Status WatchJob(const std::string& id,
                        const std::function<bool(const v1::JobEvent&)>& on_event,
                        CancelHandle* cancel = nullptr);
  absl::StatusOr<v1::Job> CancelJob(const std::string& id);
  absl::StatusOr<v1::Job> GetJob(const std::string& id);
  absl::StatusOr<v1::ListJobsResponse> ListJobs();
  absl::StatusOr<v1::ListModelsResponse> ListModels();
  absl::StatusOr<v1::GetModelResponse> GetModel(const std::string& name,
                                                int64_t version);
  absl::StatusOr<v1::TranslateResponse> Translate(
      const v1::TranslateRequest& request);
  absl::StatusOr<v1::EncodeResponse> Encode(const v1::EncodeRequest& request);

 private:
  template <typename Response, typename Request, typename Method>
  absl::StatusOr<Response> Unary(Method method, const Request& request);

  std::string address_;
  double timeout_s_;
  std::unique_ptr<v1::ModelService::Stub> stub_;
};

class RendererClient {
 public:
  RendererClient(const std::string& address, double timeout_s, const ChannelSecurity& security);
  // Calls `on_chunk` for every chunk; returning false stops the call.
  absl::Status Render(const v1::RenderRequest& request,
                      const std::function<bool(const v1::RenderChunk&)>& on_chunk);
  // Stored characters (`toonstyle character ...`).
  absl::StatusOr<v1::CharacterInfo> PutCharacter(const v1::Character& character, bool replace);
  absl::StatusOr<v1::Character> GetCharacter(const std::string& name);
  absl::StatusOr<v1::ListCharactersResponse> ListCharacters();
  absl::Status DeleteCharacter(const std::string& name);

 private:
  template <typename Response, typename Request, typename Method>
  absl::StatusOr<Response> Unary(Method method, const Request& request);

  std::string address_;
  double timeout_s_;
  std::unique_ptr<v1::Renderer::Stub> stub_;
};

// grpc::Status -> absl::Status, message prefixed "<service> at <address>: ".
absl::Status CallStatus(const grpc::Status& status, const std::string& service,
                        const std::string& address);

}  // namespace toonstyle::cli
