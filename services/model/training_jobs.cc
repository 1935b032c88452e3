#include "services/model/training_jobs.h"

#include <chrono>
#include <cstdio>

#include "absl/status/status.h"

namespace toonstyle::service {

struct TrainingJobs::Job {
  JobSnapshot snap;
  std::atomic<bool> cancel{false};
};

class TrainingJobs::Control : public JobControl {
 public:
  Control(TrainingJobs* owner, std::shared_ptr<Job> job)
      : owner_(owner), job_(std::move(job)) {}
  void Report(const std::string& stage, int max_iter,
              const nnsf::IterationRecord& record) override {
    std::lock_guard<std::mutex> lock(owner_->mu_);
    JobSnapshot& s = job_->snap;
    s.stage = stage;
    s.max_iter = max_iter;
    s.iteration = record.iteration;
    if (record.iteration > 0) ++s.total_iterations;
    s.objective = record.objective;
    s.point = record;
    ++s.sequence;
    owner_->changed_.notify_all();
  }
  bool cancelled() const override { return job_->cancel.load(); }

 private:
  TrainingJobs* owner_;
  std::shared_ptr<Job> job_;
};

TrainingJobs::TrainingJobs(int workers, JobRunner runner)
    : runner_(std::move(runner)) {
  if (workers < 1) workers = 1;
  for (int i = 0; i < workers; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

TrainingJobs::~TrainingJobs() { Shutdown(); }

void TrainingJobs::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && workers_.empty()) return;
    stopping_ = true;
    for (auto& [id, job] : jobs_) {
      job->cancel = true;
      if (job->snap.state == JobState::kQueued) {
        job->snap.state = JobState::kCancelled;
        job->snap.message = "service shutting down";
        ++job->snap.sequence;
      }
    }
    queue_.clear();
    work_.notify_all();
    changed_.notify_all();
  }
  for (auto& t : workers_) {
    if (t.joinable()) t.join();
  }
  std::lock_guard<std::mutex> lock(mu_);
  workers_.clear();
}

JobSnapshot TrainingJobs::Submit(JobSpec spec) {
  std::lock_guard<std::mutex> lock(mu_);
  auto job = std::make_shared<Job>();
  char id[32];
  std::snprintf(id, sizeof(id), "job-%06llu",
                static_cast<unsigned long long>(next_id_++));
  job->snap.id = id;
  job->snap.spec = std::move(spec);
  job->snap.state = stopping_ ? JobState::kCancelled : JobState::kQueued;
  if (stopping_) job->snap.message = "service shutting down";
  job->snap.sequence = 1;
  jobs_[job->snap.id] = job;
  if (!stopping_) {
    queue_.push_back(job);
    work_.notify_one();
  }
  return job->snap;
}

absl::StatusOr<JobSnapshot> TrainingJobs::Get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return absl::NotFoundError("no job '" + id + "'");
  return it->second->snap;
}

std::vector<JobSnapshot> TrainingJobs::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<JobSnapshot> out;
  for (const auto& [id, job] : jobs_) out.push_back(job->snap);
  return out;
}

absl::StatusOr<JobSnapshot> TrainingJobs::Cancel(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return absl::NotFoundError("no job '" + id + "'");
  Job& job = *it->second;
  job.cancel = true;
  if (job.snap.state == JobState::kQueued) {
    job.snap.state = JobState::kCancelled;
    job.snap.message = "cancelled before it started";
    ++job.snap.sequence;
    changed_.notify_all();
  }
  return job.snap;
}

absl::StatusOr<JobSnapshot> TrainingJobs::WaitForChange(
    const std::string& id, uint64_t after,
    std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return absl::NotFoundError("no job '" + id + "'");
  const std::shared_ptr<Job> job = it->second;
  changed_.wait_for(lock, timeout, [&] {
    return job->snap.sequence > after || job->snap.terminal();
  });
  return job->snap;
}

void TrainingJobs::WorkerLoop() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      work_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = queue_.front();
      queue_.pop_front();
      if (job->snap.state != JobState::kQueued) continue;  // cancelled
      job->snap.state = JobState::kRunning;
      job->snap.stage = "loading";
      ++job->snap.sequence;
      changed_.notify_all();
    }
    Control control(this, job);
    absl::StatusOr<int64_t> result = runner_(job->snap.spec, control);
    std::lock_guard<std::mutex> lock(mu_);
    JobSnapshot& s = job->snap;
    if (result.ok()) {
      s.state = JobState::kSucceeded;
      s.version = *result;
      s.stage = "done";
      s.message = "wrote " + s.spec.model + " version " + std::to_string(*result);
    } else if (job->cancel.load() ||
               result.status().code() == absl::StatusCode::kCancelled) {
      s.state = JobState::kCancelled;
      s.message = stopping_ ? "service shutting down" : "cancelled";
    } else {
      s.state = JobState::kFailed;
      s.message = std::string(result.status().message());
    }
    ++s.sequence;
    changed_.notify_all();
  }
}

}  // namespace toonstyle::service
