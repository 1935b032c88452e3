// Training jobs in the SQLite dataset database: ids from the database that
// a reopen never hands out again, the queued -> running claim taken once,
// progress round trips, the startup sweep of interrupted jobs, migration of
// a version 1 file.
#include "core/store/job_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "core/store/dataset_store.h"
#include "tests/unit/store/test_util.h"

namespace toonstyle::store {
namespace {

using ::testing::HasSubstr;
using testing::ScratchDir;

void ExpectStatus(const absl::Status& st, absl::StatusCode code, const std::string& part) {
  EXPECT_EQ(st.code(), code) << st;
  EXPECT_THAT(std::string(st.message()), HasSubstr(part)) << st;
}

std::unique_ptr<DatasetStore> Open(const ScratchDir& dir) {
  auto store = OpenSqliteDatasetStore(dir.path() / "datasets.sqlite3");
  EXPECT_TRUE(store.ok()) << store.status();
  return store.ok() ? std::move(*store) : nullptr;
}

JobRecord NewJob(const std::string& model) {
  JobRecord j;
  j.model = model;
  j.dataset = "d";
  j.options_json = R"({"rank": 4})";
  return j;
}

TEST(JobStore, IdsIncreaseAndAreNeverReusedAfterReopen) {
  ScratchDir dir;
  std::set<std::string> ids;
  std::string last;
  for (int round = 0; round < 3; ++round) {
    auto store = Open(dir);
    ASSERT_NE(store, nullptr);
    for (int i = 0; i < 4; ++i) {
      auto job = store->jobs().CreateJob(NewJob("m"));
      ASSERT_TRUE(job.ok()) << job.status();
      EXPECT_EQ(job->state, JobState::kQueued);
      EXPECT_EQ(job->options_json, R"({"rank": 4})");
      EXPECT_FALSE(job->created_at.empty());
      EXPECT_TRUE(ids.insert(job->id).second) << job->id << " handed out twice";
      // Same width, so string order is id order here.
      EXPECT_GT(job->id, last);
      last = job->id;
    }
  }
  EXPECT_EQ(ids.size(), 12u);
  EXPECT_EQ(*ids.begin(), "job-000001");
}

TEST(JobStore, ClaimIsTakenOnceAndProgressRoundTrips) {
  ScratchDir dir;
  auto store = Open(dir);
  ASSERT_NE(store, nullptr);
  JobStore& jobs = store->jobs();
  auto job = jobs.CreateJob(NewJob("m"));
  ASSERT_TRUE(job.ok()) << job.status();
  auto first = jobs.ClaimJob(job->id, "worker-a");
  auto second = jobs.ClaimJob(job->id, "worker-b");
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_TRUE(*first);
  EXPECT_FALSE(*second);

  JobRecord progress = *job;
  progress.state = JobState::kRunning;
  progress.stage = "pooled";
  progress.iteration = 17;
  progress.max_iter = 200;
  progress.total_iterations = 17;
  progress.objective = 12.5;
  ASSERT_TRUE(jobs.UpdateJob(progress).ok());
  auto got = jobs.GetJob(job->id);
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->state, JobState::kRunning);
  EXPECT_EQ(got->owner, "worker-a");
  EXPECT_EQ(got->stage, "pooled");
  EXPECT_EQ(got->iteration, 17);
  EXPECT_EQ(got->max_iter, 200);
  EXPECT_EQ(got->total_iterations, 17);
  EXPECT_DOUBLE_EQ(got->objective, 12.5);
  EXPECT_EQ(got->model, "m");
  EXPECT_EQ(got->dataset, "d");

  // A cancelled job cannot be claimed.
  auto other = jobs.CreateJob(NewJob("m"));
  ASSERT_TRUE(other.ok());
  JobRecord cancelled = *other;
  cancelled.state = JobState::kCancelled;
  ASSERT_TRUE(jobs.UpdateJob(cancelled).ok());
  auto claim = jobs.ClaimJob(other->id, "worker-a");
  ASSERT_TRUE(claim.ok());
  EXPECT_FALSE(*claim);
}

TEST(JobStore, ConcurrentClaimsGiveEachJobToOneWorker) {
  ScratchDir dir;
  auto store = Open(dir);
  ASSERT_NE(store, nullptr);
  std::vector<std::string> ids;
  for (int i = 0; i < 20; ++i) ids.push_back(store->jobs().CreateJob(NewJob("m"))->id);
  std::atomic<int> wins{0};
  std::vector<std::thread> workers;
  for (int w = 0; w < 4; ++w) {
    workers.emplace_back([&, w] {
      for (const std::string& id : ids) {
        auto r = store->jobs().ClaimJob(id, "w" + std::to_string(w));
        if (r.ok() && *r) ++wins;
      }
    });
  }
  for (auto& t : workers) t.join();
  EXPECT_EQ(wins.load(), 20);
}

TEST(JobStore, UnknownAndMalformedIdsAreNotFound) {
  ScratchDir dir;
  auto store = Open(dir);
  ASSERT_NE(store, nullptr);
  for (const char* id : {"job-000009", "job-", "job-12x", "", "../job-1", "job-0"}) {
    ExpectStatus(store->jobs().GetJob(id).status(), absl::StatusCode::kNotFound,
                 absl::StrCat("no job '", id, "'"));
  }
  JobRecord ghost = NewJob("m");
  ghost.id = "job-000042";
  ExpectStatus(store->jobs().UpdateJob(ghost), absl::StatusCode::kNotFound, "job-000042");
  ExpectStatus(store->jobs().ClaimJob("job-000042", "w").status(),
               absl::StatusCode::kNotFound, "job-000042");
  ExpectStatus(store->jobs().CreateJob(JobRecord{}).status(),
               absl::StatusCode::kInvalidArgument, "model");
}

TEST(JobStore, InterruptedJobsFailWithTheirLastProgressAndOthersStay) {
  ScratchDir dir;
  std::string running_id, queued_id, done_id;
  {
    auto store = Open(dir);
    ASSERT_NE(store, nullptr);
    JobStore& jobs = store->jobs();
    auto running = jobs.CreateJob(NewJob("m"));
    auto queued = jobs.CreateJob(NewJob("m"));
    auto done = jobs.CreateJob(NewJob("m"));
    ASSERT_TRUE(running.ok() && queued.ok() && done.ok());
    running_id = running->id;
    queued_id = queued->id;
    done_id = done->id;
    ASSERT_TRUE(*jobs.ClaimJob(running_id, "w"));
    JobRecord p = *running;
    p.state = JobState::kRunning;
    p.stage = "per-character";
    p.iteration = 40;
    p.max_iter = 300;
    p.total_iterations = 240;
    p.objective = 3.25;
    ASSERT_TRUE(jobs.UpdateJob(p).ok());
    JobRecord d = *done;
    d.state = JobState::kSucceeded;
    d.version = 3;
    d.message = "wrote m version 3";
    ASSERT_TRUE(jobs.UpdateJob(d).ok());
  }  // the process "dies" with two unfinished jobs
  auto store = Open(dir);
  ASSERT_NE(store, nullptr);
  auto swept = store->jobs().FailInterruptedJobs("interrupted: test");
  ASSERT_TRUE(swept.ok()) << swept.status();
  ASSERT_EQ(swept->size(), 2u);
  auto running = store->jobs().GetJob(running_id);
  ASSERT_TRUE(running.ok());
  EXPECT_EQ(running->state, JobState::kFailed);
  EXPECT_EQ(running->iteration, 40);
  EXPECT_EQ(running->total_iterations, 240);
  EXPECT_DOUBLE_EQ(running->objective, 3.25);
  EXPECT_THAT(running->message, HasSubstr("interrupted: test"));
  EXPECT_THAT(running->message, HasSubstr("iteration 40 of 300"));
  EXPECT_THAT(running->message, HasSubstr("objective 3.25"));
  auto queued = store->jobs().GetJob(queued_id);
  ASSERT_TRUE(queued.ok());
  EXPECT_EQ(queued->state, JobState::kFailed);
  EXPECT_THAT(queued->message, HasSubstr("before it started"));
  auto done = store->jobs().GetJob(done_id);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->state, JobState::kSucceeded);
  EXPECT_EQ(done->version, 3);
  EXPECT_EQ(done->message, "wrote m version 3");
  // A second sweep finds nothing; the history lists all three in id order.
  EXPECT_TRUE(store->jobs().FailInterruptedJobs("again")->empty());
  auto all = store->jobs().ListJobs();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 3u);
  EXPECT_EQ((*all)[0].id, running_id);
  EXPECT_EQ((*all)[2].id, done_id);
}

TEST(JobStore, VersionOneDatabaseIsMigratedKeepingItsDatasets) {
  ScratchDir dir;
  const auto file = dir.path() / "datasets.sqlite3";
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "CREATE TABLE datasets(id INTEGER PRIMARY KEY, name TEXT NOT "
                           "NULL UNIQUE, created_at TEXT NOT NULL DEFAULT 'x');"
                           "CREATE TABLE sequences(id INTEGER PRIMARY KEY AUTOINCREMENT,"
                           " dataset_id INTEGER, character TEXT, motion_class TEXT, fps "
                           "REAL, space INTEGER, unit TEXT, image_width INTEGER, "
                           "image_height INTEGER, num_frames INTEGER, points_cols "
                           "INTEGER, confidence_rows INTEGER, confidence_cols INTEGER, "
                           "points BLOB, confidence BLOB);"
                           "INSERT INTO datasets(name) VALUES('old');"
                           "PRAGMA user_version = 1;",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  auto store = OpenSqliteDatasetStore(file);
  ASSERT_TRUE(store.ok()) << store.status();
  auto info = (*store)->GetDataset("old");
  EXPECT_TRUE(info.ok()) << info.status();
  auto job = (*store)->jobs().CreateJob(NewJob("m"));
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(job->id, "job-000001");
}

TEST(JobStore, NewerSchemaIsRefused) {
  ScratchDir dir;
  const auto file = dir.path() / "datasets.sqlite3";
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "PRAGMA user_version = 99;", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  ExpectStatus(OpenSqliteDatasetStore(file).status(),
               absl::StatusCode::kFailedPrecondition, "schema version 99");
}

}  // namespace
}  // namespace toonstyle::store
