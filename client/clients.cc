#include "client/clients.h"

#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"

namespace toonstyle::cli {
namespace {

constexpr int kMaxMessageBytes = 64 * 1024 * 1024;

absl::StatusOr<std::string> ReadFile(absl::string_view flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  if (in) ss << in.rdbuf();
  if (!in || ss.str().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", flag, ": cannot read '", path, "' (missing, unreadable or empty)"));
  }
  return ss.str();
}

}  // namespace

absl::StatusOr<ChannelSecurity> LoadChannelSecurity(const std::string& ca_file,
                                                    const std::string& cert_file,
                                                    const std::string& key_file,
                                                    const std::string& server_name) {
  ChannelSecurity security;
  if (ca_file.empty()) {
    if (!cert_file.empty() || !key_file.empty() || !server_name.empty()) {
      return absl::InvalidArgumentError(
          "--tls_cert, --tls_key and --tls_server_name need --tls_ca (TLS)");
    }
    return security;
  }
  if (cert_file.empty() != key_file.empty()) {
    return absl::InvalidArgumentError("--tls_cert and --tls_key go together (mTLS)");
  }
  grpc::SslCredentialsOptions ssl;
  auto ca = ReadFile("tls_ca", ca_file);
  if (!ca.ok()) return ca.status();
  ssl.pem_root_certs = *ca;
  if (!cert_file.empty()) {
    auto cert = ReadFile("tls_cert", cert_file);
    if (!cert.ok()) return cert.status();
    auto key = ReadFile("tls_key", key_file);
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *cert;
    ssl.pem_private_key = *key;
  }
  security.credentials = grpc::SslCredentials(ssl);
  security.server_name = server_name;
  return security;
}

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address,
                                           const ChannelSecurity& security,
                                           grpc::ChannelArguments args) {
  args.SetMaxReceiveMessageSize(kMaxMessageBytes);
  args.SetMaxSendMessageSize(kMaxMessageBytes);
  if (!security.server_name.empty()) args.SetSslTargetNameOverride(security.server_name);
  return grpc::CreateCustomChannel(
      address,
      security.credentials ? security.credentials : grpc::InsecureChannelCredentials(),
      args);
}

namespace {

void SetDeadline(grpc::ClientContext* context, double timeout_s) {
  if (timeout_s > 0) {
    context->set_deadline(
        std::chrono::system_clock::now() +
        std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000)));
  }
}

}  // namespace

absl::Status CallStatus(const grpc::Status& status, const std::string& service,
                        const std::string& address) {
  if (status.ok()) return absl::OkStatus();
  std::string msg = status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE) {
    msg = absl::StrCat("not reachable (", msg, "); is it running?");
  }
  const int code = static_cast<int>(status.error_code());
  return absl::Status(static_cast<absl::StatusCode>(code),
                      absl::StrCat(service, " at ", address, ": ", msg));
}

void CancelHandle::Bind(grpc::ClientContext* context) {
  std::lock_guard<std::mutex> lock(mu_);
  context_ = context;
  if (cancelled_ && context_ != nullptr) context_->TryCancel();
}

void CancelHandle::Unbind() {
  std::lock_guard<std::mutex> lock(mu_);
  context_ = nullptr;
}

void CancelHandle::Cancel() {
  std::lock_guard<std::mutex> lock(mu_);
  cancelled_ = true;
  if (context_ != nullptr) context_->TryCancel();
}

bool CancelHandle::cancelled() const {
  std::lock_guard<std::mutex> lock(mu_);
  return cancelled_;
}

// --- Extractor ---

ExtractorClient::ExtractorClient(const std::string& address, double timeout_s,
                                 const ChannelSecurity& security)
    : address_(address),
      timeout_s_(timeout_s),
      stub_(v1::Extractor::NewStub(MakeChannel(address, security))) {}

absl::StatusOr<v1::ImportMotionResponse> ExtractorClient::ImportMotion(
    const v1::ImportMotionRequest& request) {
  grpc::ClientContext context;
  SetDeadline(&context, timeout_s_);
  v1::ImportMotionResponse response;
  auto st = CallStatus(stub_->ImportMotion(&context, request, &response),
                       "extractor", address_);
  if (!st.ok()) return st;
  return response;
}

absl::StatusOr<v1::ExtractProgress> ExtractorClient::ExtractClip(
    const std::function<bool(v1::ClipChunk*, absl::Status*)>& next_chunk,
    const std::function<void(const v1::ExtractProgress&)>& on_progress, CancelHandle* cancel) {
  grpc::ClientContext context;
  SetDeadline(&context, timeout_s_);
  if (cancel != nullptr) cancel->Bind(&context);
  auto stream = stub_->ExtractClip(&context);
  absl::Status local;
  v1::ClipChunk chunk;
  while (local.ok() && next_chunk(&chunk, &local)) {
    if (!stream->Write(chunk)) break;  // the server ended the call: Finish says why
    chunk.Clear();
  }
  if (!local.ok()) context.TryCancel();
  stream->WritesDone();
  v1::ExtractProgress p, last;
  bool got = false;
  while (stream->Read(&p)) {
    if (on_progress) on_progress(p);
    last = p;
    got = true;
  }
  const grpc::Status status = stream->Finish();
  if (cancel != nullptr) cancel->Unbind();
  if (!local.ok()) return local;
  if (cancel != nullptr && cancel->cancelled()) return absl::CancelledError("extraction cancelled");
  if (auto st = CallStatus(status, "extractor", address_); !st.ok()) return st;
  if (!got || !last.has_sequence()) {
    return absl::InternalError(absl::StrCat("extractor at ", address_,
                                            ": the call ended without a sequence"));
  }
  return last;
}

// --- Model service ---

ModelClient::ModelClient(const std::string& address, double timeout_s,
                                 const ChannelSecurity& security)
    : address_(address),
      timeout_s_(timeout_s),
      stub_(v1::ModelService::NewStub(MakeChannel(address, security))) {}

template <typename Response, typename Request, typename Method>
absl::StatusOr<Response> ModelClient::Unary(Method method,
                                            const Request& request) {
  grpc::ClientContext context;
  SetDeadline(&context, timeout_s_);
  Response response;
  auto st = CallStatus((stub_.get()->*method)(&context, request, &response),
                       "model service", address_);
  if (!st.ok()) return st;
  return response;
}

absl::StatusOr<v1::Dataset> ModelClient::CreateDataset(const std::string& name) {
  v1::CreateDatasetRequest r;
  r.set_name(name);
  return Unary<v1::Dataset>(&v1::ModelService::Stub::CreateDataset, r);
}

absl::StatusOr<v1::AddSequencesResponse> ModelClient::AddSequences(
    const v1::AddSequencesRequest& request) {
  return Unary<v1::AddSequencesResponse>(&v1::ModelService::Stub::AddSequences,
                                         request);
}

absl::StatusOr<v1::ListDatasetsResponse> ModelClient::ListDatasets() {
  return Unary<v1::ListDatasetsResponse>(&v1::ModelService::Stub::ListDatasets,
                                         v1::ListDatasetsRequest());
}

absl::StatusOr<v1::GetDatasetResponse> ModelClient::GetDataset(
    const std::string& name) {
  v1::GetDatasetRequest r;
  r.set_name(name);
  return Unary<v1::GetDatasetResponse>(&v1::ModelService::Stub::GetDataset, r);
}

absl::Status ModelClient::DeleteDataset(const std::string& name) {
  v1::DeleteDatasetRequest r;
  r.set_name(name);
  return Unary<v1::DeleteDatasetResponse>(
             &v1::ModelService::Stub::DeleteDataset, r)
      .status();
}

absl::StatusOr<v1::Job> ModelClient::StartTraining(
    const v1::TrainRequest& request) {
  auto r = Unary<v1::StartTrainingResponse>(
      &v1::ModelService::Stub::StartTraining, request);
  if (!r.ok()) return r.status();
  return r->job();
}

absl::Status ModelClient::WatchJob(
    const std::string& id,
    const std::function<bool(const v1::JobEvent&)>& on_event,
    CancelHandle* cancel) {
  grpc::ClientContext context;
  if (cancel != nullptr) cancel->Bind(&context);
  v1::WatchJobRequest request;
  request.set_id(id);
  auto reader = stub_->WatchJob(&context, request);
  v1::JobEvent event;
  bool stopped = false;
  while (reader->Read(&event)) {
    if (!on_event(event)) {
      stopped = true;
      context.TryCancel();
      break;
    }
  }
  const grpc::Status status = reader->Finish();
  const bool was_cancelled = cancel != nullptr && cancel->cancelled();
  if (cancel != nullptr) cancel->Unbind();
  if (stopped || was_cancelled) {
    return absl::CancelledError("stopped watching");
  }
  return CallStatus(status, "model service", address_);
}

absl::StatusOr<v1::Job> ModelClient::CancelJob(const std::string& id) {
  v1::CancelJobRequest r;
  r.set_id(id);
  return Unary<v1::Job>(&v1::ModelService::Stub::CancelJob, r);
}

absl::StatusOr<v1::Job> ModelClient::GetJob(const std::string& id) {
  v1::GetJobRequest r;
  r.set_id(id);
  return Unary<v1::Job>(&v1::ModelService::Stub::GetJob, r);
}

absl::StatusOr<v1::ListJobsResponse> ModelClient::ListJobs() {
  return Unary<v1::ListJobsResponse>(&v1::ModelService::Stub::ListJobs,
                                     v1::ListJobsRequest());
}

absl::StatusOr<v1::ListModelsResponse> ModelClient::ListModels() {
  return Unary<v1::ListModelsResponse>(&v1::ModelService::Stub::ListModels,
                                       v1::ListModelsRequest());
}

absl::StatusOr<v1::GetModelResponse> ModelClient::GetModel(
    const std::string& name, int64_t version) {
  v1::GetModelRequest r;
  r.set_name(name);
  r.set_version(version);
  return Unary<v1::GetModelResponse>(&v1::ModelService::Stub::GetModel, r);
}

absl::StatusOr<v1::TranslateResponse> ModelClient::Translate(
    const v1::TranslateRequest& request) {
  return Unary<v1::TranslateResponse>(&v1::ModelService::Stub::Translate,
                                      request);
}

absl::StatusOr<v1::EncodeResponse> ModelClient::Encode(
    const v1::EncodeRequest& request) {
  return Unary<v1::EncodeResponse>(&v1::ModelService::Stub::Encode, request);
}

// --- Renderer ---

RendererClient::RendererClient(const std::string& address, double timeout_s,
                                 const ChannelSecurity& security)
    : address_(address),
      timeout_s_(timeout_s),
      stub_(v1::Renderer::NewStub(MakeChannel(address, security))) {}

absl::Status RendererClient::Render(
    const v1::RenderRequest& request,
    const std::function<bool(const v1::RenderChunk&)>& on_chunk) {
  grpc::ClientContext context;
  SetDeadline(&context, timeout_s_);
  auto reader = stub_->Render(&context, request);
  v1::RenderChunk chunk;
  bool stopped = false;
  while (reader->Read(&chunk)) {
    if (!on_chunk(chunk)) {
      stopped = true;
      context.TryCancel();
      break;
    }
  }
  const grpc::Status status = reader->Finish();
  if (stopped) return absl::CancelledError("render stopped by the client");
  return CallStatus(status, "renderer", address_);
}

template <typename Response, typename Request, typename Method>
absl::StatusOr<Response> RendererClient::Unary(Method method, const Request& request) {
  grpc::ClientContext context;
  SetDeadline(&context, timeout_s_);
  Response response;
  auto st = CallStatus((stub_.get()->*method)(&context, request, &response), "renderer",
                       address_);
  if (!st.ok()) return st;
  return response;
}

absl::StatusOr<v1::CharacterInfo> RendererClient::PutCharacter(const v1::Character& character,
                                                               bool replace) {
  v1::PutCharacterRequest r;
  *r.mutable_character() = character;
  r.set_replace(replace);
  return Unary<v1::CharacterInfo>(&v1::Renderer::Stub::PutCharacter, r);
}

absl::StatusOr<v1::Character> RendererClient::GetCharacter(const std::string& name) {
  v1::GetCharacterRequest r;
  r.set_name(name);
  return Unary<v1::Character>(&v1::Renderer::Stub::GetCharacter, r);
}

absl::StatusOr<v1::ListCharactersResponse> RendererClient::ListCharacters() {
  return Unary<v1::ListCharactersResponse>(&v1::Renderer::Stub::ListCharacters,
                                           v1::ListCharactersRequest());
}

absl::Status RendererClient::DeleteCharacter(const std::string& name) {
  v1::DeleteCharacterRequest r;
  r.set_name(name);
  return Unary<v1::DeleteCharacterResponse>(&v1::Renderer::Stub::DeleteCharacter, r).status();
}

}  // namespace toonstyle::cli
