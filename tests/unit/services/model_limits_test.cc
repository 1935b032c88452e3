// The model service's request limits through ModelCore (ModelLimits): a
// training request over a limit is refused at StartTraining, before any job
// is queued, naming the field and the flag; psi's length is checked against
// the dataset; the queue of pending jobs is capped.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include "core/sample/motion_generator.h"
#include "services/model/model_core.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class ModelLimitsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() / ("toonstyle_model_limits_test_" +
                                        std::to_string(::getpid()) + "_" +
                                        std::to_string(counter++));
    fs::remove_all(dir_);
  }
  void TearDown() override {
    if (core_) core_->Shutdown();
    core_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // A core with `limits` and the sample library (3 motion classes) as "d".
  void Start(const ModelLimits& limits) {
    ModelCoreOptions options;
    options.data_dir = dir_;
    options.training_threads = 1;
    options.limits = limits;
    auto logger = std::make_shared<spdlog::logger>(
        "model_limits_test", std::make_shared<spdlog::sinks::null_sink_mt>());
    auto core = ModelCore::Create(options, logger);
    ASSERT_TRUE(core.ok()) << core.status();
    core_ = std::move(*core);
    auto lib = sample::GenerateSampleLibrary({});
    ASSERT_TRUE(lib.ok()) << lib.status();
    ASSERT_TRUE(core_->AddSequences("d", *lib, /*create_if_missing=*/true).ok());
  }
  absl::Status Train(const std::function<void(nnsf::NnsfOptions*)>& edit,
                     const std::string& model = "m", const std::string& dataset = "d") {
    JobSpec spec{model, dataset, style::DefaultTranslationOptions()};
    edit(&spec.options);
    return core_->StartTraining(spec).status();
  }
  void ExpectStatus(const absl::Status& st, absl::StatusCode code, const std::string& part) {
    EXPECT_EQ(st.code(), code) << st;
    EXPECT_THAT(std::string(st.message()), HasSubstr(part));
  }

  fs::path dir_;
  std::unique_ptr<ModelCore> core_;
};

TEST_F(ModelLimitsTest, TrainingOverALimitIsRefusedNamingFieldAndFlag) {
  ModelLimits limits;
  limits.max_rank = 32;
  limits.max_iter = 1000;
  limits.max_encode_iter = 500;
  Start(limits);
  const auto kExhausted = absl::StatusCode::kResourceExhausted;
  ExpectStatus(Train([](auto* o) { o->rank = 2147483647; }), kExhausted,
               "options.rank: 2147483647 is over this server's limit of 32 (--max_rank)");
  ExpectStatus(Train([](auto* o) { o->max_iter = 1001; }), kExhausted,
               "options.max_iter: 1001 iterations is over this server's limit of 1000 (--max_iter)");
  ExpectStatus(Train([](auto* o) { o->pooled_iter = 5000; }), kExhausted, "options.pooled_iter");
  ExpectStatus(Train([](auto* o) { o->encode_iter = 501; }), kExhausted, "(--max_encode_iter)");
  ExpectStatus(Train([](auto* o) { o->rank = 0; }), absl::StatusCode::kInvalidArgument, "rank");
  // Nothing was queued by any of them.
  auto jobs = core_->jobs().List();
  ASSERT_TRUE(jobs.ok()) << jobs.status();
  EXPECT_TRUE(jobs->empty());
}

TEST_F(ModelLimitsTest, PsiMustHaveOneWeightPerKeptClassDirection) {
  Start({});
  // 3 motion classes at rank 8: min(3, 8) = 3 weights.
  ExpectStatus(Train([](auto* o) {
                 o->rank = 8;
                 o->psi = {1, 1, 1, 1, 1, 1, 1};
               }),
               absl::StatusCode::kInvalidArgument,
               "options.psi: 7 weights given, dataset 'd' with 3 motion classes at rank 8 needs "
               "min(classes, rank) = 3");
  EXPECT_TRUE(Train([](auto* o) {
                o->rank = 8;
                o->max_iter = 5;
                o->pooled_iter = 5;
                o->psi = {1, 0.5, 0.25};
              }).ok());
}

TEST_F(ModelLimitsTest, NamesAreCheckedBeforeTheRepositoryOrDatasets) {
  Start({});
  for (const std::string& bad :
       std::vector<std::string>{"..", "../x", "/etc", "", std::string(200, 'a')}) {
    ExpectStatus(Train([](auto*) {}, bad), absl::StatusCode::kInvalidArgument, "model: model name");
    ExpectStatus(Train([](auto*) {}, "m", bad), absl::StatusCode::kInvalidArgument,
                 "dataset: dataset name");
    ExpectStatus(core_->AddSequences(bad, *sample::GenerateSampleLibrary({}), true).status(),
                 absl::StatusCode::kInvalidArgument, "dataset: dataset name");
  }
  EXPECT_FALSE(fs::exists(dir_ / "x"));
  EXPECT_FALSE(fs::exists(dir_.parent_path() / "x"));
}

TEST_F(ModelLimitsTest, PendingJobsAreCapped) {
  ModelLimits limits;
  limits.max_jobs = 3;
  Start(limits);
  auto slow = [](nnsf::NnsfOptions* o) {
    o->max_iter = 20000;
    o->pooled_iter = 20000;
    o->tol = 1e-300;
  };
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(Train(slow).ok()) << i;
  ExpectStatus(Train(slow), absl::StatusCode::kResourceExhausted,
               "3 training jobs already queued or running, this server's limit (--max_jobs)");
}

}  // namespace
}  // namespace toonstyle::service
