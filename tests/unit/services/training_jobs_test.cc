// TrainingJobs on a real SQLite job store: every job is a row (ids from the
// store, continued by a new TrainingJobs on the same file), progress and the
// final state are written through, history outlives the object, and
// Shutdown cancels a running job with a clear message.
#include "services/model/training_jobs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <chrono>
#include <thread>

#include "core/store/dataset_store.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class TrainingJobsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() /
           ("toonstyle_training_jobs_test_" + std::to_string(::getpid()) + "_" +
            std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    Reopen();
  }
  void TearDown() override {
    store_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void Reopen() {
    store_.reset();
    auto store = store::OpenSqliteDatasetStore(dir_ / "datasets.sqlite3");
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = std::move(*store);
  }
  std::unique_ptr<TrainingJobs> MakeJobs(JobRunner runner) {
    TrainingJobsOptions options;
    options.progress_interval = std::chrono::milliseconds(0);  // write every report
    options.owner = "test-worker";
    return std::make_unique<TrainingJobs>(options, &store_->jobs(), std::move(runner),
                                          nullptr);
  }
  static JobSpec Spec() {
    JobSpec spec;
    spec.model = "m";
    spec.dataset = "d";
    spec.options.rank = 5;
    return spec;
  }
  static JobSnapshot WaitTerminal(TrainingJobs& jobs, const std::string& id) {
    for (;;) {
      auto snap = jobs.WaitForChange(id, 0, std::chrono::milliseconds(50));
      EXPECT_TRUE(snap.ok()) << snap.status();
      if (!snap.ok() || snap->terminal()) return snap.ok() ? *snap : JobSnapshot{};
    }
  }
  // The job's row once it is terminal: the row is written just after the
  // job's snapshot turns terminal (a few microseconds later), so a reader
  // right after WaitTerminal may still see "running"; waits up to 5 s.
  absl::StatusOr<store::JobRecord> StoredWhenTerminal(const std::string& id) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    for (;;) {
      absl::StatusOr<store::JobRecord> row = store_->jobs().GetJob(id);
      if (!row.ok() || std::chrono::steady_clock::now() > until) return row;
      if (row->state != store::JobState::kQueued && row->state != store::JobState::kRunning) return row;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  static nnsf::IterationRecord Point(int iteration, double objective) {
    nnsf::IterationRecord r;
    r.iteration = iteration;
    r.objective = objective;
    return r;
  }

  fs::path dir_;
  std::unique_ptr<store::DatasetStore> store_;
};

TEST_F(TrainingJobsTest, FinishedJobsAreStoredAndOutliveTheirTrainingJobs) {
  std::string first_id;
  {
    auto jobs = MakeJobs([](const JobSpec&, JobControl& control) -> absl::StatusOr<int64_t> {
      for (int i = 1; i <= 5; ++i) control.Report("pooled", 5, Point(i, 10.0 / i));
      return 7;
    });
    auto started = jobs->Submit(Spec());
    ASSERT_TRUE(started.ok()) << started.status();
    first_id = started->id;
    EXPECT_FALSE(started->created_at.empty());
    const JobSnapshot done = WaitTerminal(*jobs, first_id);
    EXPECT_EQ(done.state, JobState::kSucceeded) << done.message;
    auto row = StoredWhenTerminal(first_id);
    ASSERT_TRUE(row.ok()) << row.status();
    EXPECT_EQ(row->state, store::JobState::kSucceeded);
    EXPECT_EQ(row->version, 7);
    EXPECT_EQ(row->total_iterations, 5);
    EXPECT_DOUBLE_EQ(row->objective, 2.0);
    EXPECT_EQ(row->owner, "test-worker");
  }
  Reopen();  // a restart: new store connection, new TrainingJobs
  auto jobs = MakeJobs([](const JobSpec&, JobControl&) -> absl::StatusOr<int64_t> {
    return absl::InternalError("boom");
  });
  auto old = jobs->Get(first_id);
  ASSERT_TRUE(old.ok()) << old.status();
  EXPECT_EQ(old->state, JobState::kSucceeded);
  EXPECT_EQ(old->version, 7);
  EXPECT_EQ(old->spec.options.rank, 5);  // the options round-trip as JSON
  EXPECT_EQ(old->created_at, store_->jobs().GetJob(first_id)->created_at);
  auto watched = jobs->WaitForChange(first_id, 0, std::chrono::milliseconds(10));
  ASSERT_TRUE(watched.ok());
  EXPECT_TRUE(watched->terminal());

  auto second = jobs->Submit(Spec());
  ASSERT_TRUE(second.ok());
  EXPECT_NE(second->id, first_id);
  EXPECT_GT(second->id, first_id);
  const JobSnapshot failed = WaitTerminal(*jobs, second->id);
  EXPECT_EQ(failed.state, JobState::kFailed);
  EXPECT_EQ(failed.message, "boom");
  auto list = jobs->List();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[0].id, first_id);
  EXPECT_EQ((*list)[1].state, JobState::kFailed);
  EXPECT_EQ(StoredWhenTerminal(second->id)->message, "boom");
}

TEST_F(TrainingJobsTest, ProgressIsWrittenWhileRunningAndShutdownCancels) {
  std::atomic<bool> reported{false};
  auto jobs = MakeJobs([&](const JobSpec&, JobControl& control) -> absl::StatusOr<int64_t> {
    for (int i = 1; i <= 3; ++i) control.Report("per-character", 300, Point(i, 5.0 - i));
    reported = true;
    while (!control.cancelled()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return absl::CancelledError("stopped");
  });
  auto started = jobs->Submit(Spec());
  ASSERT_TRUE(started.ok());
  while (!reported) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  auto row = store_->jobs().GetJob(started->id);
  ASSERT_TRUE(row.ok());
  EXPECT_EQ(row->state, store::JobState::kRunning);
  EXPECT_EQ(row->stage, "per-character");
  EXPECT_EQ(row->iteration, 3);
  EXPECT_EQ(row->max_iter, 300);
  EXPECT_DOUBLE_EQ(row->objective, 2.0);

  auto queued = jobs->Submit(Spec());  // waits behind the running one
  ASSERT_TRUE(queued.ok());
  jobs->Shutdown();
  for (const std::string& id : {started->id, queued->id}) {
    auto snap = jobs->Get(id);
    ASSERT_TRUE(snap.ok());
    EXPECT_EQ(snap->state, JobState::kCancelled) << id;
    EXPECT_THAT(snap->message, HasSubstr("shutting down")) << id;
    auto stored = store_->jobs().GetJob(id);
    ASSERT_TRUE(stored.ok());
    EXPECT_EQ(stored->state, store::JobState::kCancelled) << id;
  }
  EXPECT_EQ(store_->jobs().GetJob(started->id)->iteration, 3);
  auto refused = jobs->Submit(Spec());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("server shutting down"));
}

TEST_F(TrainingJobsTest, CancelOfAQueuedJobIsStoredAndItNeverRuns) {
  std::atomic<bool> release{false};
  std::atomic<int> runs{0};
  auto jobs = MakeJobs([&](const JobSpec&, JobControl& control) -> absl::StatusOr<int64_t> {
    ++runs;
    while (!release && !control.cancelled()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return 1;
  });
  auto first = jobs->Submit(Spec());
  auto second = jobs->Submit(Spec());
  ASSERT_TRUE(first.ok() && second.ok());
  auto cancelled = jobs->Cancel(second->id);
  ASSERT_TRUE(cancelled.ok());
  EXPECT_EQ(cancelled->state, JobState::kCancelled);
  release = true;
  EXPECT_EQ(WaitTerminal(*jobs, first->id).state, JobState::kSucceeded);
  EXPECT_EQ(StoredWhenTerminal(second->id)->state, store::JobState::kCancelled);
  jobs->Shutdown();
  EXPECT_EQ(runs.load(), 1);
}

}  // namespace
}  // namespace toonstyle::service
