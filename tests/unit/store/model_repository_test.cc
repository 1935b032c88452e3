// ModelRepository: versions, verification, crash safety (a forked child
// dies mid-write), corruption fallback and concurrent writers.
#include "core/store/model_repository.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <thread>

#include "core/store/file_util.h"
#include "core/store/npy.h"
#include "tests/unit/store/test_util.h"

namespace toonstyle::store {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::ScratchDir;

std::map<std::string, Eigen::MatrixXd> Matrices(double scale) {
  // Shapes of a small NNSF model (nnsf.md section 2): W r by k, V k by d.
  return {{"W", Eigen::MatrixXd::Constant(3, 5, scale)},
          {"V_nezha", Eigen::MatrixXd::Identity(5, 34) * scale},
          {"V_wukong", Eigen::MatrixXd::Constant(5, 34, -scale)}};
}

std::unique_ptr<ModelRepository> OpenOrDie(const fs::path& root,
                                           ModelRepository::Options o = {}) {
  auto repo = ModelRepository::Open(root, std::move(o));
  EXPECT_TRUE(repo.ok()) << repo.status();
  return repo.ok() ? *std::move(repo) : nullptr;
}

TEST(ModelRepository, WritesNumberedVersionsAndLoadsNewestOrByNumber) {
  ScratchDir dir;
  auto repo = OpenOrDie(dir.path() / "models");
  ASSERT_NE(repo, nullptr);
  absl::StatusOr<int64_t> v1 =
      repo->WriteVersion("nnsf", {{"rank", 5}, {"alpha", 0.1}}, Matrices(1));
  absl::StatusOr<int64_t> v2 =
      repo->WriteVersion("nnsf", {{"rank", 5}, {"alpha", 0.2}}, Matrices(2));
  ASSERT_TRUE(v1.ok()) << v1.status();
  ASSERT_TRUE(v2.ok()) << v2.status();
  EXPECT_EQ(*v1, 1);
  EXPECT_EQ(*v2, 2);
  ASSERT_TRUE(repo->WriteVersion("other", nullptr, {}).ok());

  EXPECT_THAT(*repo->ListModels(), ElementsAre("nnsf", "other"));
  EXPECT_THAT(*repo->ListVersions("nnsf"), ElementsAre(1, 2));

  absl::StatusOr<ModelRepository::Version> latest = repo->Load("nnsf");
  ASSERT_TRUE(latest.ok()) << latest.status();
  EXPECT_EQ(latest->version, 2);
  EXPECT_EQ(latest->meta["alpha"], 0.2);
  ASSERT_EQ(latest->matrices.size(), 3u);
  EXPECT_EQ(latest->matrices.at("V_wukong"), Matrices(2).at("V_wukong"));

  absl::StatusOr<ModelRepository::Version> first = repo->Load("nnsf", 1);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->meta["alpha"], 0.1);
  EXPECT_EQ(first->matrices.at("W"), Matrices(1).at("W"));

  // The files are plain .npy, readable without the repository.
  absl::StatusOr<Eigen::MatrixXd> w =
      ReadNpyFile(dir.path() / "models" / "nnsf" / "1" / "W.npy");
  ASSERT_TRUE(w.ok()) << w.status();
  EXPECT_EQ(*w, Matrices(1).at("W"));
}

TEST(ModelRepository, MetaHasCallerFieldsChecksumsShapesAndTimestamp) {
  ScratchDir dir;
  auto repo = OpenOrDie(dir.path());
  ASSERT_TRUE(repo->WriteVersion("m", {{"trainer", "hoyer"}}, Matrices(1)).ok());
  absl::StatusOr<nlohmann::json> meta = repo->ReadMeta("m", 1);
  ASSERT_TRUE(meta.ok()) << meta.status();
  EXPECT_EQ((*meta)["trainer"], "hoyer");
  EXPECT_EQ((*meta)["model"], "m");
  EXPECT_EQ((*meta)["version"], 1);
  const std::string created = (*meta)["created_at"];
  EXPECT_EQ(created.size(), 20u);  // YYYY-MM-DDTHH:MM:SSZ
  EXPECT_EQ(created[10], 'T');
  EXPECT_EQ(created.back(), 'Z');
  const nlohmann::json& v = (*meta)["files"]["V_nezha.npy"];
  EXPECT_EQ(v["shape"], nlohmann::json::array({5, 34}));
  EXPECT_EQ(v["sha256"].get<std::string>().size(), 64u);
  const std::string bytes = *ReadWholeFile(dir.path() / "m/1/V_nezha.npy");
  EXPECT_EQ(v["bytes"], bytes.size());
  EXPECT_EQ(bytes, EncodeNpy(Matrices(1).at("V_nezha")));
}

TEST(ModelRepository, UnknownIsNotFoundAndBadNamesAreInvalid) {
  ScratchDir dir;
  auto repo = OpenOrDie(dir.path());
  ASSERT_TRUE(repo->WriteVersion("m", {}, Matrices(1)).ok());
  auto missing = repo->Load("ghost");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("ghost"));
  EXPECT_EQ(repo->Load("m", 7).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(repo->ReadMeta("m", 7).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(repo->ListVersions("ghost").status().code(),
            absl::StatusCode::kNotFound);
  for (const char* bad : {"", ".hidden", "..", "a/b", "x y", "caf\xc3\xa9"}) {
    auto st = repo->WriteVersion(bad, {}, Matrices(1));
    EXPECT_EQ(st.status().code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_EQ(repo->Load(bad).status().code(),
              absl::StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_EQ(repo->WriteVersion(std::string(101, 'a'), {}, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(repo->WriteVersion(std::string(100, 'a'), {}, {}).ok());
  EXPECT_EQ(repo->WriteVersion("m", {}, {{"../evil", Eigen::MatrixXd(1, 1)}})
                .status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(repo->WriteVersion("m", nlohmann::json::array(), {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(*repo->ListVersions("m"), ElementsAre(1));
}

TEST(ModelRepository, CrashMidWriteLeavesOldVersionAndNoNewOne) {
  ScratchDir dir;
  {
    auto repo = OpenOrDie(dir.path());
    ASSERT_TRUE(repo->WriteVersion("m", {{"gen", 1}}, Matrices(1)).ok());
  }
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child dies abruptly after the second matrix file is on disk:
    // no destructors, no cleanup, like a power cut or SIGKILL.
    ModelRepository::Options o;
    int files = 0;
    o.fault_injection = [&files](std::string_view stage) {
      if (stage.starts_with("file_written:") && ++files == 2) ::_exit(42);
    };
    auto repo = ModelRepository::Open(dir.path(), o);
    if (!repo.ok()) ::_exit(1);
    (void)(*repo)->WriteVersion("m", {{"gen", 2}}, Matrices(2));
    ::_exit(0);  // the hook did not fire: the test below will fail
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 42);

  auto repo = OpenOrDie(dir.path());
  EXPECT_THAT(*repo->ListVersions("m"), ElementsAre(1));
  int tmp_dirs = 0;
  for (const auto& e : fs::directory_iterator(dir.path() / "m")) {
    if (e.path().filename().string().starts_with(".tmp-")) ++tmp_dirs;
  }
  EXPECT_EQ(tmp_dirs, 1);  // the crashed write's leftovers
  std::vector<std::string> warnings;
  auto loaded = repo->Load("m", 0, &warnings);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->version, 1);
  EXPECT_EQ(loaded->meta["gen"], 1);
  EXPECT_TRUE(warnings.empty());

  int removed = 0;
  ASSERT_TRUE(repo->RemoveStaleTemp(&removed).ok());
  EXPECT_EQ(removed, 1);
  for (const auto& e : fs::directory_iterator(dir.path() / "m")) {
    EXPECT_FALSE(e.path().filename().string().starts_with(".tmp-"));
  }
  // The next write continues the numbering as if nothing had happened.
  EXPECT_EQ(*repo->WriteVersion("m", {{"gen", 2}}, Matrices(2)), 2);
}

TEST(ModelRepository, HookSeesEveryStageInOrder) {
  ScratchDir dir;
  ModelRepository::Options o;
  std::vector<std::string> stages;
  o.fault_injection = [&](std::string_view s) { stages.emplace_back(s); };
  auto repo = OpenOrDie(dir.path(), o);
  ASSERT_TRUE(repo->WriteVersion("m", {}, Matrices(1)).ok());
  EXPECT_THAT(stages, ElementsAre("tmp_created", "file_written:V_nezha.npy",
                                  "file_written:V_wukong.npy",
                                  "file_written:W.npy", "meta_written",
                                  "before_rename", "renamed"));
}

TEST(ModelRepository, CorruptFileIsDataLossAndNewestFallsBack) {
  ScratchDir dir;
  auto repo = OpenOrDie(dir.path());
  ASSERT_TRUE(repo->WriteVersion("m", {{"gen", 1}}, Matrices(1)).ok());
  ASSERT_TRUE(repo->WriteVersion("m", {{"gen", 2}}, Matrices(2)).ok());
  const fs::path victim = dir.path() / "m" / "2" / "V_nezha.npy";
  {
    // Flip bytes in the data section (the header stays valid).
    std::fstream f(victim, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.write("\xde\xad\xbe\xef", 4);
  }
  auto explicit2 = repo->Load("m", 2);
  EXPECT_EQ(explicit2.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(explicit2.status().message(), HasSubstr("V_nezha.npy"));
  EXPECT_THAT(explicit2.status().message(), HasSubstr("sha256 mismatch"));

  std::vector<std::string> warnings;
  auto newest = repo->Load("m", 0, &warnings);
  ASSERT_TRUE(newest.ok()) << newest.status();
  EXPECT_EQ(newest->version, 1);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("version 2"));
  EXPECT_THAT(warnings[0], HasSubstr("V_nezha.npy"));

  // Other kinds of damage, each named.
  fs::remove(dir.path() / "m" / "1" / "W.npy");
  EXPECT_THAT(repo->Load("m", 1).status().message(),
              HasSubstr("W.npy is missing"));
  ASSERT_TRUE(WriteFileSynced(dir.path() / "m/1/meta.json", "{\"files\": ").ok());
  auto bad_meta = repo->Load("m", 1);
  EXPECT_EQ(bad_meta.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(bad_meta.status().message(), HasSubstr("meta.json"));
  auto none = repo->Load("m");
  EXPECT_EQ(none.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(none.status().message(), HasSubstr("no version of model 'm'"));
}

TEST(ModelRepository, ConcurrentWritersGetDistinctVersions) {
  ScratchDir dir;
  auto repo = OpenOrDie(dir.path());
  // A second instance on the same root takes part too.
  auto other = OpenOrDie(dir.path());
  constexpr int kThreads = 4;
  constexpr int kPerThread = 3;
  std::vector<std::vector<int64_t>> got(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      ModelRepository& r = t % 2 == 0 ? *repo : *other;
      for (int i = 0; i < kPerThread; ++i) {
        auto v = r.WriteVersion("m", {{"writer", t}}, Matrices(t + 1));
        if (v.ok()) got[t].push_back(*v);
      }
    });
  }
  for (std::thread& th : threads) th.join();
  std::set<int64_t> all;
  for (const auto& g : got) {
    EXPECT_EQ(g.size(), static_cast<size_t>(kPerThread));
    all.insert(g.begin(), g.end());
  }
  EXPECT_EQ(all.size(), static_cast<size_t>(kThreads * kPerThread));
  EXPECT_EQ(*all.begin(), 1);
  EXPECT_EQ(*all.rbegin(), kThreads * kPerThread);
  for (int t = 0; t < kThreads; ++t) {
    for (int64_t v : got[t]) {
      auto loaded = repo->Load("m", v);
      ASSERT_TRUE(loaded.ok()) << loaded.status();
      EXPECT_EQ(loaded->meta["writer"], t);
      EXPECT_EQ(loaded->matrices.at("W"), Matrices(t + 1).at("W"));
    }
  }
}

TEST(ModelRepository, ForkedWriterProcessesNeverCollide) {
  // Separate processes do not share the mutex: only the no-replace rename
  // keeps their numbers apart.
  ScratchDir dir;
  std::vector<pid_t> kids;
  for (int k = 0; k < 3; ++k) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ModelRepository::Options o;
      o.sync = false;
      auto repo = ModelRepository::Open(dir.path(), o);
      int ok = 0;
      for (int i = 0; repo.ok() && i < 5; ++i) {
        auto v = (*repo)->WriteVersion("m", {{"kid", k}}, Matrices(k));
        if (!v.ok()) std::fprintf(stderr, "kid %d: %s\n", k, v.status().ToString().c_str());
        ok += v.ok();
      }
      ::_exit(ok == 5 ? 0 : 1);
    }
    kids.push_back(pid);
  }
  for (pid_t pid : kids) {
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  auto repo = OpenOrDie(dir.path());
  auto versions = repo->ListVersions("m");
  ASSERT_TRUE(versions.ok());
  EXPECT_EQ(versions->size(), 15u);
  EXPECT_EQ(versions->back(), 15);
  for (int64_t v : *versions) EXPECT_TRUE(repo->Load("m", v).ok()) << v;
}

}  // namespace
}  // namespace toonstyle::store
