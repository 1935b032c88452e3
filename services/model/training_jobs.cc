#include "services/model/training_jobs.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/style/style_model.h"

namespace toonstyle::service {
namespace {

using Clock = std::chrono::steady_clock;

std::string DefaultOwner() {
  char host[256] = {0};
  if (::gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  const auto now = std::chrono::duration_cast<std::chrono::milliseconds>(
                       std::chrono::system_clock::now().time_since_epoch())
                       .count();
  return absl::StrCat(host, ":", ::getpid(), ":", now);
}

store::JobRecord ToRecord(const JobSnapshot& s) {
  store::JobRecord r;
  r.id = s.id;
  r.model = s.spec.model;
  r.dataset = s.spec.dataset;
  r.options_json = style::OptionsToJson(s.spec.options).dump();
  r.state = s.state;
  r.stage = s.stage;
  r.iteration = s.iteration;
  r.max_iter = s.max_iter;
  r.total_iterations = s.total_iterations;
  r.objective = s.objective;
  r.message = s.message;
  r.version = s.version;
  return r;
}

// A stored job that no live job of this process stands for.
JobSnapshot FromRecord(const store::JobRecord& r) {
  JobSnapshot s;
  s.id = r.id;
  s.spec.model = r.model;
  s.spec.dataset = r.dataset;
  const nlohmann::json j = nlohmann::json::parse(r.options_json, nullptr, false);
  if (!j.is_discarded()) {
    if (auto options = style::OptionsFromJson(j); options.ok()) s.spec.options = *options;
  }
  s.state = r.state;
  s.stage = r.stage;
  s.iteration = r.iteration;
  s.max_iter = r.max_iter;
  s.total_iterations = r.total_iterations;
  s.objective = r.objective;
  s.message = r.message;
  s.version = r.version;
  s.created_at = r.created_at;
  s.sequence = 1;
  return s;
}

}  // namespace

struct TrainingJobs::Job {
  JobSnapshot snap;             // guarded by TrainingJobs::mu_
  Clock::time_point persisted;  // last progress write; guarded by mu_
  std::atomic<bool> cancel{false};
  std::mutex persist_mu;        // orders this job's store writes
  uint64_t persisted_sequence = 0;  // guarded by persist_mu
};

class TrainingJobs::Control : public JobControl {
 public:
  Control(TrainingJobs* owner, std::shared_ptr<Job> job)
      : owner_(owner), job_(std::move(job)) {}
  void Report(const std::string& stage, int max_iter,
              const nnsf::IterationRecord& record) override {
    bool due = false;
    {
      std::lock_guard<std::mutex> lock(owner_->mu_);
      JobSnapshot& s = job_->snap;
      const auto now = Clock::now();
      due = s.stage != stage || now - job_->persisted >= owner_->options_.progress_interval;
      if (due) job_->persisted = now;
      s.stage = stage;
      s.max_iter = max_iter;
      s.iteration = record.iteration;
      if (record.iteration > 0) ++s.total_iterations;
      s.objective = record.objective;
      s.point = record;
      ++s.sequence;
      owner_->changed_.notify_all();
    }
    if (due) owner_->Persist(job_);
  }
  bool cancelled() const override { return job_->cancel.load(); }

 private:
  TrainingJobs* owner_;
  std::shared_ptr<Job> job_;
};

TrainingJobs::TrainingJobs(TrainingJobsOptions options, store::JobStore* store,
                           JobRunner runner, std::shared_ptr<spdlog::logger> logger)
    : options_([&] {
        if (options.workers < 1) options.workers = 1;
        if (options.owner.empty()) options.owner = DefaultOwner();
        return options;
      }()),
      store_(store),
      runner_(std::move(runner)),
      logger_(std::move(logger)) {
  for (int i = 0; i < options_.workers; ++i) {
    workers_.emplace_back([this] { WorkerLoop(); });
  }
}

TrainingJobs::~TrainingJobs() { Shutdown(); }

void TrainingJobs::Persist(const std::shared_ptr<Job>& job) {
  std::lock_guard<std::mutex> order(job->persist_mu);
  store::JobRecord record;
  uint64_t sequence = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    record = ToRecord(job->snap);
    sequence = job->snap.sequence;
  }
  if (sequence <= job->persisted_sequence) return;
  if (absl::Status st = store_->UpdateJob(record); !st.ok()) {
    if (logger_) {
      logger_->error("event=job_store_write_failed job={} message=\"{}\"", record.id,
                     std::string(st.message()));
    }
    return;
  }
  job->persisted_sequence = sequence;
}

void TrainingJobs::Shutdown() {
  std::vector<std::shared_ptr<Job>> changed;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && workers_.empty()) return;
    stopping_ = true;
    for (auto& [id, job] : jobs_) {
      job->cancel = true;
      if (job->snap.state == JobState::kQueued) {
        job->snap.state = JobState::kCancelled;
        job->snap.message = "server shutting down";
        ++job->snap.sequence;
        changed.push_back(job);
      }
    }
    queue_.clear();
    work_.notify_all();
    changed_.notify_all();
  }
  for (const auto& job : changed) Persist(job);
  for (auto& t : workers_) {
    if (t.joinable()) t.join();
  }
  std::lock_guard<std::mutex> lock(mu_);
  workers_.clear();
}

absl::StatusOr<JobSnapshot> TrainingJobs::Submit(JobSpec spec) {
  std::lock_guard<std::mutex> lock(mu_);
  if (stopping_) return absl::UnavailableError("server shutting down");
  auto job = std::make_shared<Job>();
  job->snap.spec = std::move(spec);
  // Under mu_, so ids enter the queue in the order the store gave them out.
  absl::StatusOr<store::JobRecord> record = store_->CreateJob(ToRecord(job->snap));
  if (!record.ok()) return record.status();
  job->snap.id = record->id;
  job->snap.created_at = record->created_at;
  job->snap.state = JobState::kQueued;
  job->snap.sequence = 1;
  job->persisted_sequence = 1;
  jobs_[job->snap.id] = job;
  queue_.push_back(job);
  work_.notify_one();
  return job->snap;
}

absl::StatusOr<JobSnapshot> TrainingJobs::Get(const std::string& id) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = jobs_.find(id);
    if (it != jobs_.end()) return it->second->snap;
  }
  absl::StatusOr<store::JobRecord> record = store_->GetJob(id);
  if (!record.ok()) return record.status();
  return FromRecord(*record);
}

absl::StatusOr<std::vector<JobSnapshot>> TrainingJobs::List() const {
  absl::StatusOr<std::vector<store::JobRecord>> records = store_->ListJobs();
  if (!records.ok()) return records.status();
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<JobSnapshot> out;
  out.reserve(records->size());
  for (const store::JobRecord& r : *records) {
    auto it = jobs_.find(r.id);
    out.push_back(it != jobs_.end() ? it->second->snap : FromRecord(r));
  }
  return out;
}

absl::StatusOr<JobSnapshot> TrainingJobs::Cancel(const std::string& id) {
  std::shared_ptr<Job> job;
  JobSnapshot snap;
  bool changed = false;
  {
    std::unique_lock<std::mutex> lock(mu_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) {
      lock.unlock();
      return Get(id);  // finished before this process started
    }
    job = it->second;
    job->cancel = true;
    if (job->snap.state == JobState::kQueued) {
      job->snap.state = JobState::kCancelled;
      job->snap.message = "cancelled before it started";
      ++job->snap.sequence;
      changed = true;
      changed_.notify_all();
    }
    snap = job->snap;
  }
  if (changed) Persist(job);
  return snap;
}

absl::StatusOr<JobSnapshot> TrainingJobs::WaitForChange(
    const std::string& id, uint64_t after,
    std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) {
    lock.unlock();
    return Get(id);  // a stored job: it changes no more
  }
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
      job->persisted = Clock::now();
      ++job->snap.sequence;
      changed_.notify_all();
    }
    // The store's claim is the commit point of "running" (a row cancelled
    // meanwhile stays cancelled).
    absl::StatusOr<int64_t> result = absl::CancelledError("cancelled before it started");
    absl::StatusOr<bool> claimed = store_->ClaimJob(job->snap.id, options_.owner);
    if (!claimed.ok()) {
      result = absl::Status(claimed.status().code(),
                            absl::StrCat("cannot record the job's start: ",
                                         claimed.status().message()));
    } else if (*claimed) {
      Persist(job);
      Control control(this, job);
      result = runner_(job->snap.spec, control);
    }
    {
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
        s.message = stopping_ ? absl::StrCat("server shutting down (stopped in stage ", s.stage,
                                             " at iteration ", s.iteration, ")")
                              : "cancelled";
      } else {
        s.state = JobState::kFailed;
        s.message = std::string(result.status().message());
      }
      ++s.sequence;
      changed_.notify_all();
    }
    Persist(job);
  }
}

}  // namespace toonstyle::service
