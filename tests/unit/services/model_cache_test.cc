// The model service's cache of loaded and refused versions: a corrupt
// newest version is read and hashed once, remembered (with the reason)
// until its files change, the newest good version serves meanwhile, and
// ListModels shows the refusal.
#include "services/model/model_cache.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>

#include "core/sample/motion_generator.h"
#include "services/common/server.h"
#include "services/model/model_core.h"
#include "services/model/model_service.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class ModelCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() / ("toonstyle_model_cache_test_" +
                                        std::to_string(::getpid()) + "_" +
                                        std::to_string(counter++));
    fs::remove_all(dir_);
    auto repo = store::ModelRepository::Open(dir_ / "models");
    ASSERT_TRUE(repo.ok()) << repo.status();
    repo_ = std::move(*repo);
    // Two versions of one small model.
    auto lib = sample::GenerateSampleLibrary({});
    ASSERT_TRUE(lib.ok()) << lib.status();
    nnsf::NnsfOptions options = style::DefaultTranslationOptions();
    options.rank = 6;
    options.max_iter = 10;
    options.pooled_iter = 10;
    auto model = style::TrainStyleModel(*lib, options);
    ASSERT_TRUE(model.ok()) << model.status();
    for (int v = 1; v <= 2; ++v) {
      auto written = repo_->WriteVersion("m", style::ModelMeta(*model),
                                         style::ModelMatrices(*model));
      ASSERT_TRUE(written.ok()) << written.status();
      ASSERT_EQ(*written, v);
    }
    file_ = dir_ / "models" / "m" / "2" / "V_000.npy";
    std::ifstream in(file_, std::ios::binary);
    good_bytes_.assign(std::istreambuf_iterator<char>(in), {});
    ASSERT_GT(good_bytes_.size(), 300u);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // Replaces the file (new inode and mtime) with `bytes`.
  void Rewrite(const std::string& bytes) {
    const fs::path tmp = file_.string() + ".new";
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      out << bytes;
    }
    fs::rename(tmp, file_);
  }
  void Corrupt() {
    std::string bad = good_bytes_;
    bad[200] ^= 0x55;
    Rewrite(bad);
  }

  fs::path dir_, file_;
  std::string good_bytes_;
  std::unique_ptr<store::ModelRepository> repo_;
};

TEST_F(ModelCacheTest, RefusedVersionIsRememberedUntilItsFilesChange) {
  Corrupt();
  ModelCache cache(repo_.get(), 8, nullptr);
  auto first = cache.Get("m", 0);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->version, 1);
  ASSERT_EQ(first->warnings.size(), 1u);
  EXPECT_THAT(first->warnings[0], HasSubstr("sha256 mismatch"));
  EXPECT_EQ(cache.loads(), 2);  // version 2 refused, version 1 loaded

  for (int i = 0; i < 20; ++i) {
    auto again = cache.Get("m", 0);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->version, 1);
    EXPECT_EQ(again->model, first->model);  // the same loaded object
    EXPECT_EQ(again->warnings, first->warnings);
  }
  auto explicit_v2 = cache.Get("m", 2);
  EXPECT_EQ(explicit_v2.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(std::string(explicit_v2.status().message()), HasSubstr("V_000.npy"));
  EXPECT_EQ(cache.loads(), 2) << "a remembered refusal was read again";
  auto refusal = cache.Refusal("m", 2);
  ASSERT_TRUE(refusal.has_value());
  EXPECT_THAT(*refusal, HasSubstr("version 2"));
  EXPECT_FALSE(cache.Refusal("m", 1).has_value());

  // Still corrupt, but a new file: read once more, refused again.
  Corrupt();
  EXPECT_FALSE(cache.Refusal("m", 2).has_value());  // no longer known
  EXPECT_EQ(cache.Get("m", 0)->version, 1);
  EXPECT_EQ(cache.loads(), 3);
  EXPECT_TRUE(cache.Refusal("m", 2).has_value());

  // Repaired: the newest version serves.
  Rewrite(good_bytes_);
  auto repaired = cache.Get("m", 0);
  ASSERT_TRUE(repaired.ok()) << repaired.status();
  EXPECT_EQ(repaired->version, 2);
  EXPECT_TRUE(repaired->warnings.empty());
  EXPECT_EQ(cache.loads(), 4);
  EXPECT_FALSE(cache.Refusal("m", 2).has_value());
}

TEST_F(ModelCacheTest, NegativeVersionAndUnknownModelAreNamed) {
  ModelCache cache(repo_.get(), 8, nullptr);
  EXPECT_EQ(cache.Get("m", -1).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(cache.Get("nope", 0).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(cache.Get("m", 9).status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ModelCacheTest, ListModelsShowsTheRefusalWithItsReason) {
  ModelCoreOptions options;
  options.data_dir = dir_;
  auto core = ModelCore::Create(options, MakeServiceLogger("model_cache_test", "off"));
  ASSERT_TRUE(core.ok()) << core.status();
  ModelServiceImpl service(core->get(), MakeServiceLogger("model_cache_test", "off"));
  auto list = [&] {
    v1::ListModelsResponse resp;
    EXPECT_TRUE(service.ListModels(nullptr, nullptr, &resp).ok());
    EXPECT_EQ(resp.models_size(), 1);
    return resp.models_size() == 1 ? resp.models(0) : v1::ModelInfo();
  };
  EXPECT_TRUE(list().versions(1).refused().empty());
  Corrupt();
  v1::GetModelRequest get;
  get.set_name("m");
  v1::GetModelResponse got;
  ASSERT_TRUE(service.GetModel(nullptr, &get, &got).ok());
  EXPECT_EQ(got.version().version(), 1);
  v1::ModelInfo info = list();
  ASSERT_EQ(info.versions_size(), 2);
  EXPECT_TRUE(info.versions(0).refused().empty());
  EXPECT_THAT(info.versions(1).refused(), HasSubstr("sha256 mismatch"));
  EXPECT_EQ(info.versions(1).rank(), 6);  // its meta.json still reads

  // A version whose meta.json does not parse is listed as refused too.
  std::ofstream(dir_ / "models" / "m" / "1" / "meta.json", std::ios::trunc) << "{";
  info = list();
  EXPECT_THAT(info.versions(0).refused(), HasSubstr("does not parse"));
  (*core)->Shutdown();
}

}  // namespace
}  // namespace toonstyle::service
