// Integration, issue 10 "state that survives": the real service binaries
// killed and restarted. Training jobs outlive a kill -9 of the model
// service (reported failed with their last progress, ids never reused);
// SIGTERM stops a long render and a training at once with a clear status
// and the processes exit within the grace period; with port 0 a server
// listens on the one port its port file names.
#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <filesystem>
#include <iostream>
#include <thread>
#include <vector>

#include "core/sample/motion_generator.h"
#include "services/common/convert.h"
#include "tests/integration/cluster.h"
#include "toonstyle/v1/model.grpc.pb.h"
#include "toonstyle/v1/renderer.grpc.pb.h"

namespace toonstyle::testing {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

void AddSampleDataset(v1::ModelService::Stub* model) {
  v1::AddSequencesRequest add;
  add.set_dataset("sample");
  add.set_create_if_missing(true);
  const auto lib = sample::GenerateSampleLibrary({});
  ASSERT_TRUE(lib.ok()) << lib.status();
  for (const auto& s : *lib) *add.add_sequences() = service::ToProto(s);
  v1::AddSequencesResponse added;
  const grpc::Status st = Call(&v1::ModelService::Stub::AddSequences, model, add, &added);
  ASSERT_TRUE(st.ok()) << st.error_message();
}

v1::TrainRequest Training(int max_iter) {
  v1::TrainRequest train;
  train.set_dataset("sample");
  train.set_model("m");
  train.mutable_options()->set_rank(10);
  train.mutable_options()->set_max_iter(max_iter);
  train.mutable_options()->set_pooled_iter(max_iter);
  train.mutable_options()->set_tol(1e-300);  // never converges: runs to max_iter
  return train;
}

TEST(StateSurvives, JobKilledMidTrainingIsFailedAfterRestartAndIdsAreNotReused) {
  ServiceCluster cluster(WorkDir("kill9"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  auto model = v1::ModelService::NewStub(cluster.Channel("model"));
  AddSampleDataset(model.get());

  // One job that finishes, one that a kill -9 interrupts.
  v1::StartTrainingResponse done_start;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::StartTraining, model.get(), Training(20),
                   &done_start).ok());
  const v1::Job done = WaitForJob(model.get(), done_start.job().id());
  ASSERT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.message();

  v1::StartTrainingResponse long_start;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::StartTraining, model.get(), Training(20000),
                   &long_start).ok());
  const std::string killed_id = long_start.job().id();
  v1::Job seen;
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  do {
    seen = GetJob(model.get(), killed_id);
    ASSERT_FALSE(Terminal(seen)) << "finished before the kill: " << seen.message();
    ASSERT_LT(Clock::now(), deadline) << "no progress within 60 s";
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  } while (seen.total_iterations() < 20);
  // Longer than the progress write interval (500 ms): what we saw is stored.
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  ASSERT_FALSE(Terminal(GetJob(model.get(), killed_id)));
  cluster.Kill("model");

  ASSERT_TRUE(cluster.Start(&error)) << error;  // only the model restarts
  model = v1::ModelService::NewStub(cluster.Channel("model"));
  const v1::Job after = GetJob(model.get(), killed_id);
  EXPECT_EQ(after.state(), v1::JOB_STATE_FAILED) << after.message();
  EXPECT_NE(after.message().find("interrupted"), std::string::npos) << after.message();
  EXPECT_NE(after.message().find("last objective"), std::string::npos) << after.message();
  EXPECT_GE(after.total_iterations(), seen.total_iterations());
  EXPECT_GT(after.iteration(), 0);
  EXPECT_TRUE(std::isfinite(after.objective()) && after.objective() > 0) << after.objective();
  EXPECT_EQ(after.model(), "m");
  EXPECT_EQ(after.dataset(), "sample");
  EXPECT_FALSE(after.created_at().empty());
  EXPECT_EQ(after.created_at(), long_start.job().created_at());

  // History: the finished job is still there, as it was.
  const v1::Job done_after = GetJob(model.get(), done.id());
  EXPECT_EQ(done_after.state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(done_after.version(), done.version());
  v1::ListJobsResponse list;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::ListJobs, model.get(), v1::ListJobsRequest(),
                   &list).ok());
  ASSERT_EQ(list.jobs_size(), 2);
  EXPECT_EQ(list.jobs(0).id(), done.id());
  EXPECT_EQ(list.jobs(1).id(), killed_id);
  EXPECT_EQ(list.jobs(1).state(), v1::JOB_STATE_FAILED);
  {  // watching a stored job gives its final state and ends
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    v1::WatchJobRequest w;
    w.set_id(killed_id);
    auto reader = model->WatchJob(&ctx, w);
    v1::JobEvent ev;
    ASSERT_TRUE(reader->Read(&ev));
    EXPECT_EQ(ev.job().state(), v1::JOB_STATE_FAILED);
    while (reader->Read(&ev)) {
    }
    EXPECT_TRUE(reader->Finish().ok());
  }

  // A new job gets a new id, not job-000001 again.
  v1::StartTrainingResponse next;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::StartTraining, model.get(), Training(20),
                   &next).ok());
  EXPECT_NE(next.job().id(), killed_id);
  EXPECT_NE(next.job().id(), done.id());
  EXPECT_GT(next.job().id(), killed_id);
  EXPECT_EQ(WaitForJob(model.get(), next.job().id()).state(), v1::JOB_STATE_SUCCEEDED);
  const auto codes = cluster.Stop();
  for (const auto& [name, code] : codes) EXPECT_EQ(code, 0) << name << cluster.Logs(name);
  if (!HasFailure()) fs::remove_all(cluster.work());
}

TEST(StateSurvives, SigtermStopsALongRenderAndATrainingWithinTheGracePeriod) {
  ServiceCluster cluster(WorkDir("sigterm"));  // services run with --grace_ms=3000
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  auto model = v1::ModelService::NewStub(cluster.Channel("model"));
  auto renderer = v1::Renderer::NewStub(cluster.Channel("renderer"));
  AddSampleDataset(model.get());
  v1::StartTrainingResponse training;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::StartTraining, model.get(), Training(20000),
                   &training).ok());

  // A render of 20,000 frames: far longer than the grace period.
  auto lib = sample::GenerateSampleLibrary({});
  ASSERT_TRUE(lib.ok());
  SkeletonSequence seq = (*lib)[0];
  const Eigen::MatrixXd clip = seq.points;
  const int frames = 20000;
  seq.points.resize(frames, clip.cols());
  for (int f = 0; f < frames; ++f) seq.points.row(f) = clip.row(f % clip.rows());
  seq.confidence = Eigen::MatrixXd::Ones(frames, seq.confidence.cols() ? seq.confidence.cols() : 17);
  v1::RenderRequest req;
  *req.mutable_sequence() = service::ToProto(seq);
  req.set_format(v1::OUTPUT_FORMAT_MP4);
  req.mutable_style()->set_width(320);
  req.mutable_style()->set_height(320);
  std::atomic<int> frames_done{0};
  grpc::Status render_status;
  std::thread render([&] {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(300));
    auto reader = renderer->Render(&ctx, req);
    v1::RenderChunk chunk;
    while (reader->Read(&chunk)) frames_done = chunk.frames_done();
    render_status = reader->Finish();
  });
  // A watcher of the training: its stream ends too, with the job's final
  // state or UNAVAILABLE, never left open until the deadline.
  grpc::Status watch_status;
  v1::JobState watched_state = v1::JOB_STATE_UNSPECIFIED;
  std::thread watch([&] {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(300));
    v1::WatchJobRequest w;
    w.set_id(training.job().id());
    auto reader = model->WatchJob(&ctx, w);
    v1::JobEvent ev;
    while (reader->Read(&ev)) watched_state = ev.job().state();
    watch_status = reader->Finish();
  });
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  while ((frames_done < 10 || GetJob(model.get(), training.job().id()).total_iterations() < 10) &&
         Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (frames_done < 10) {  // stop first: the threads must not outlive the test
    cluster.Stop();
    render.join();
    watch.join();
    FAIL() << "the render did not start: " << render_status.error_message();
  }

  const auto sigterm = Clock::now();
  const auto codes = cluster.Stop(/*timeout_s=*/20);
  const double stop_s = std::chrono::duration<double>(Clock::now() - sigterm).count();
  render.join();
  watch.join();
  for (const auto& [name, code] : codes) EXPECT_EQ(code, 0) << name << cluster.Logs(name);
  if (watch_status.ok()) {
    EXPECT_EQ(watched_state, v1::JOB_STATE_CANCELLED);
  } else {
    EXPECT_EQ(watch_status.error_code(), grpc::StatusCode::UNAVAILABLE)
        << watch_status.error_message();
    EXPECT_NE(watch_status.error_message().find("server shutting down"), std::string::npos)
        << watch_status.error_message();
  }
  // The render and the training stop at once, and no call is left to wait
  // for (this test's idle connections do not hold the exit either). Before,
  // the render ran to the deadline and the exit came after it.
  EXPECT_LT(stop_s, 1.5) << "the services did not exit at once; logs:\n"
                         << cluster.Logs("extractor") << cluster.Logs("model")
                         << cluster.Logs("renderer");
  std::cout << "stop after SIGTERM: " << stop_s << " s; watch ended with "
            << (watch_status.ok() ? "OK" : watch_status.error_message()) << "\n";
  EXPECT_LT(frames_done.load(), frames);
  EXPECT_EQ(render_status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << render_status.error_message();
  EXPECT_NE(render_status.error_message().find("server shutting down"), std::string::npos)
      << render_status.error_message();

  // The training was cancelled, and its record says why.
  ASSERT_TRUE(cluster.Start(&error)) << error;
  model = v1::ModelService::NewStub(cluster.Channel("model"));
  const v1::Job job = GetJob(model.get(), training.job().id());
  EXPECT_EQ(job.state(), v1::JOB_STATE_CANCELLED) << job.message();
  EXPECT_NE(job.message().find("server shutting down"), std::string::npos) << job.message();
  EXPECT_GT(job.total_iterations(), 0);
  cluster.Stop();
  if (!HasFailure()) fs::remove_all(cluster.work());
}

TEST(StateSurvives, SigtermLetsAUnaryCallInFlightFinish) {
  ServiceCluster cluster(WorkDir("drain"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  auto model = v1::ModelService::NewStub(cluster.Channel("model"));
  AddSampleDataset(model.get());
  v1::StartTrainingResponse started;
  ASSERT_TRUE(Call(&v1::ModelService::Stub::StartTraining, model.get(), Training(20),
                   &started).ok());
  ASSERT_EQ(WaitForJob(model.get(), started.job().id()).state(), v1::JOB_STATE_SUCCEEDED);

  // A translation of 5,000 frames (about 0.25 s here) is in flight when
  // SIGTERM comes; it is answered, not cut.
  auto lib = sample::GenerateSampleLibrary({});
  ASSERT_TRUE(lib.ok());
  SkeletonSequence seq = (*lib)[0];
  const SkeletonSequence clip = seq;
  const int frames = 5000;
  seq.points.resize(frames, clip.points.cols());
  seq.confidence.resize(clip.confidence.size() ? frames : 0, clip.confidence.cols());
  for (int f = 0; f < frames; ++f) {
    seq.points.row(f) = clip.points.row(f % clip.points.rows());
    if (seq.confidence.size()) seq.confidence.row(f) = clip.confidence.row(f % clip.points.rows());
  }
  v1::TranslateRequest tr;
  tr.set_model("m");
  *tr.mutable_source() = service::ToProto(seq);
  tr.set_target_character(lib->back().character);
  grpc::Status translated;
  v1::TranslateResponse trr;
  double translate_s = 0;
  std::thread call([&] {
    const auto t0 = Clock::now();
    translated = Call(&v1::ModelService::Stub::Translate, model.get(), tr, &trr);
    translate_s = std::chrono::duration<double>(Clock::now() - t0).count();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto codes = cluster.Stop();
  call.join();
  std::cout << "translate took " << translate_s << " s\n";
  EXPECT_GT(translate_s, 0.05) << "finished before SIGTERM: nothing was in flight";
  EXPECT_EQ(codes.at("model"), 0) << cluster.Logs("model");
  EXPECT_TRUE(translated.ok()) << translated.error_message();
  EXPECT_EQ(trr.sequence().num_frames(), frames);
  if (!HasFailure()) fs::remove_all(cluster.work());
}

// TCP ports `pid` listens on: its socket inodes matched against the
// LISTEN rows (state 0A) of /proc/net/tcp and tcp6.
std::set<int> ListeningPorts(pid_t pid) {
  std::set<std::string> inodes;
  const fs::path fds = fs::path("/proc") / std::to_string(pid) / "fd";
  for (const auto& e : fs::directory_iterator(fds)) {
    std::error_code ec;
    const std::string target = fs::read_symlink(e.path(), ec).string();
    if (!ec && target.rfind("socket:[", 0) == 0) {
      inodes.insert(target.substr(8, target.size() - 9));
    }
  }
  std::set<int> ports;
  for (const char* table : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream row(line);
      std::string slot, local, remote, state, queues, timer, retr, uid, timeout, inode;
      row >> slot >> local >> remote >> state >> queues >> timer >> retr >> uid >> timeout >>
          inode;
      if (state == "0A" && inodes.count(inode)) {
        ports.insert(std::stoi(local.substr(local.find(':') + 1), nullptr, 16));
      }
    }
  }
  return ports;
}

TEST(StateSurvives, WithPortZeroEachServerListensOnlyOnThePortInItsPortFile) {
  ServiceCluster cluster(WorkDir("ports"));
  std::string error;
  ASSERT_TRUE(cluster.Start(&error)) << error;
  for (const char* name : {"extractor", "model", "renderer"}) {
    const ServiceProcess& p = cluster.service(name);
    ASSERT_GT(p.port, 0) << name;
    EXPECT_EQ(ListeningPorts(p.pid), std::set<int>{p.port}) << name;
  }
  const auto codes = cluster.Stop();
  for (const auto& [name, code] : codes) EXPECT_EQ(code, 0) << name;
  if (!HasFailure()) fs::remove_all(cluster.work());
}

}  // namespace
}  // namespace toonstyle::testing
