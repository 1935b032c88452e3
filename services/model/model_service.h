// toonstyle.v1.ModelService: thin adapters from RPCs to ModelCore. Every
// handler checks its request, converts protos to core types, calls the core
// and maps absl::Status through ToGrpcStatus (services/common/status.h).
//
// Thread-safety: handlers run on gRPC's thread pool; all state is in
// ModelCore, which is thread-safe.
#pragma once

#include <memory>

#include "services/model/model_core.h"
#include "toonstyle/v1/model.grpc.pb.h"

namespace toonstyle::service {

// Proto options -> core options; zero/negative fields take the defaults.
absl::StatusOr<nnsf::NnsfOptions> OptionsFromProto(const v1::NnsfOptions& in);

class ModelServiceImpl final : public v1::ModelService::Service {
 public:
  ModelServiceImpl(ModelCore* core, std::shared_ptr<spdlog::logger> logger)
      : core_(core), logger_(std::move(logger)) {}

  grpc::Status CreateDataset(grpc::ServerContext*, const v1::CreateDatasetRequest*,
                             v1::Dataset*) override;
  grpc::Status AddSequences(grpc::ServerContext*, const v1::AddSequencesRequest*,
                            v1::AddSequencesResponse*) override;
  grpc::Status ListDatasets(grpc::ServerContext*, const v1::ListDatasetsRequest*,
                            v1::ListDatasetsResponse*) override;
  grpc::Status GetDataset(grpc::ServerContext*, const v1::GetDatasetRequest*,
                          v1::GetDatasetResponse*) override;
  grpc::Status DeleteDataset(grpc::ServerContext*, const v1::DeleteDatasetRequest*,
                             v1::DeleteDatasetResponse*) override;
  grpc::Status StartTraining(grpc::ServerContext*, const v1::TrainRequest*,
                             v1::StartTrainingResponse*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const v1::WatchJobRequest*,
                        grpc::ServerWriter<v1::JobEvent>*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const v1::CancelJobRequest*,
                         v1::Job*) override;
  grpc::Status GetJob(grpc::ServerContext*, const v1::GetJobRequest*, v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*,
                        v1::ListJobsResponse*) override;
  grpc::Status ListModels(grpc::ServerContext*, const v1::ListModelsRequest*,
                          v1::ListModelsResponse*) override;
  grpc::Status GetModel(grpc::ServerContext*, const v1::GetModelRequest*,
                        v1::GetModelResponse*) override;
  grpc::Status Translate(grpc::ServerContext*, const v1::TranslateRequest*,
                         v1::TranslateResponse*) override;
  grpc::Status Encode(grpc::ServerContext*, const v1::EncodeRequest*,
                      v1::EncodeResponse*) override;

 private:
  grpc::Status Fail(const char* rpc, const absl::Status& status) const;
  ModelCore* core_;
  std::shared_ptr<spdlog::logger> logger_;
};

}  // namespace toonstyle::service
