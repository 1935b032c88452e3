// SQLite JobStore: one row per job, state as text, the id from
// AUTOINCREMENT (never reused) formatted as "job-%06d".
#include "core/store/sqlite_job_store.h"

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/store/sqlite_util.h"
#include "core/store/strings.h"

namespace toonstyle::store {

const char* const kSqliteJobsSchema = R"sql(
CREATE TABLE jobs(
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  model TEXT NOT NULL,
  dataset TEXT NOT NULL,
  options TEXT NOT NULL,
  state TEXT NOT NULL,
  stage TEXT NOT NULL DEFAULT '',
  iteration INTEGER NOT NULL DEFAULT 0,
  max_iter INTEGER NOT NULL DEFAULT 0,
  total_iterations INTEGER NOT NULL DEFAULT 0,
  objective REAL NOT NULL DEFAULT 0,
  message TEXT NOT NULL DEFAULT '',
  version INTEGER NOT NULL DEFAULT 0,
  owner TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
  updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')));
CREATE INDEX jobs_by_state ON jobs(state, id);
)sql";

namespace {

constexpr const char* kColumns =
    "id, model, dataset, options, state, stage, iteration, max_iter, "
    "total_iterations, objective, message, version, owner, created_at, "
    "updated_at";

std::string IdText(int64_t row) { return absl::StrFormat("job-%06d", row); }

// "job-<digits>" -> row id; false for anything else.
bool ParseId(std::string_view id, int64_t* row) {
  constexpr std::string_view kPrefix = "job-";
  if (!id.starts_with(kPrefix) || id.size() == kPrefix.size() ||
      id.size() > kPrefix.size() + 18) {
    return false;
  }
  int64_t v = 0;
  for (char c : id.substr(kPrefix.size())) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  *row = v;
  return v > 0;
}

absl::Status UnknownJob(std::string_view id) {
  return absl::NotFoundError(absl::StrCat("no job '", Sv(id), "'"));
}

bool ParseState(std::string_view text, JobState* state) {
  for (JobState s : {JobState::kQueued, JobState::kRunning, JobState::kSucceeded,
                     JobState::kFailed, JobState::kCancelled}) {
    if (JobStateName(s) == text) {
      *state = s;
      return true;
    }
  }
  return false;
}

absl::StatusOr<JobRecord> RowToJob(const SqlStmt& s) {
  JobRecord j;
  j.id = IdText(s.Int(0));
  j.model = s.Text(1);
  j.dataset = s.Text(2);
  j.options_json = s.Text(3);
  const std::string state = s.Text(4);
  if (!ParseState(state, &j.state)) {
    return absl::DataLossError(
        absl::StrCat("job '", j.id, "': unknown state '", state, "'"));
  }
  j.stage = s.Text(5);
  j.iteration = static_cast<int>(s.Int(6));
  j.max_iter = static_cast<int>(s.Int(7));
  j.total_iterations = static_cast<int>(s.Int(8));
  j.objective = s.Double(9);
  j.message = s.Text(10);
  j.version = s.Int(11);
  j.owner = s.Text(12);
  j.created_at = s.Text(13);
  j.updated_at = s.Text(14);
  return j;
}

// Where an interrupted job was, for its failure message.
std::string Progress(const JobRecord& j) {
  if (j.state == JobState::kQueued) return "before it started";
  if (j.stage.empty() || j.total_iterations == 0) {
    return absl::StrCat("while ", j.stage.empty() ? "starting" : j.stage,
                        ", before its first iteration");
  }
  return absl::StrCat("in stage ", j.stage, " at iteration ", j.iteration, " of ",
                      j.max_iter, " (", j.total_iterations,
                      " in all), last objective ", j.objective);
}

}  // namespace

absl::StatusOr<JobRecord> SqliteJobStore::CreateJob(const JobRecord& job) {
  if (job.model.empty()) return absl::InvalidArgumentError("job model: empty");
  if (job.dataset.empty()) return absl::InvalidArgumentError("job dataset: empty");
  std::lock_guard<std::mutex> lock(*mu_);
  SqlStmt s(db_,
            "INSERT INTO jobs(model, dataset, options, state) VALUES(?, ?, ?, ?)");
  s.Bind(1, job.model).Bind(2, job.dataset).Bind(3, job.options_json);
  s.Bind(4, JobStateName(JobState::kQueued));
  if (absl::Status st = s.Run(); !st.ok()) return st;
  return GetLocked(sqlite3_last_insert_rowid(db_));
}

absl::StatusOr<bool> SqliteJobStore::ClaimJob(std::string_view id,
                                              std::string_view owner) {
  int64_t row = 0;
  if (!ParseId(id, &row)) return UnknownJob(id);
  std::lock_guard<std::mutex> lock(*mu_);
  SqlStmt s(db_,
            "UPDATE jobs SET state = 'running', owner = ?, "
            "updated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') "
            "WHERE id = ? AND state = 'queued'");
  s.Bind(1, owner).Bind(2, row);
  if (absl::Status st = s.Run(); !st.ok()) return st;
  if (sqlite3_changes(db_) == 1) return true;
  if (absl::StatusOr<JobRecord> j = GetLocked(row); !j.ok()) return j.status();
  return false;
}

absl::Status SqliteJobStore::UpdateJob(const JobRecord& job) {
  int64_t row = 0;
  if (!ParseId(job.id, &row)) return UnknownJob(job.id);
  std::lock_guard<std::mutex> lock(*mu_);
  SqlStmt s(db_,
            "UPDATE jobs SET state = ?, stage = ?, iteration = ?, max_iter = ?, "
            "total_iterations = ?, objective = ?, message = ?, version = ?, "
            "updated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') WHERE id = ?");
  s.Bind(1, JobStateName(job.state)).Bind(2, job.stage);
  s.Bind(3, int64_t{job.iteration}).Bind(4, int64_t{job.max_iter});
  s.Bind(5, int64_t{job.total_iterations}).Bind(6, job.objective);
  s.Bind(7, job.message).Bind(8, job.version).Bind(9, row);
  if (absl::Status st = s.Run(); !st.ok()) return st;
  if (sqlite3_changes(db_) != 1) return UnknownJob(job.id);
  return absl::OkStatus();
}

absl::StatusOr<JobRecord> SqliteJobStore::GetJob(std::string_view id) const {
  int64_t row = 0;
  if (!ParseId(id, &row)) return UnknownJob(id);
  std::lock_guard<std::mutex> lock(*mu_);
  return GetLocked(row);
}

absl::StatusOr<JobRecord> SqliteJobStore::GetLocked(int64_t row) const {
  const std::string sql = absl::StrCat("SELECT ", kColumns, " FROM jobs WHERE id = ?");
  SqlStmt s(db_, sql.c_str());
  s.Bind(1, row);
  if (s.Step()) return RowToJob(s);
  if (!s.status().ok()) return s.status();
  return UnknownJob(IdText(row));
}

absl::StatusOr<std::vector<JobRecord>> SqliteJobStore::ListJobs() const {
  std::lock_guard<std::mutex> lock(*mu_);
  const std::string sql = absl::StrCat("SELECT ", kColumns, " FROM jobs ORDER BY id");
  SqlStmt s(db_, sql.c_str());
  std::vector<JobRecord> out;
  while (s.Step()) {
    absl::StatusOr<JobRecord> j = RowToJob(s);
    if (!j.ok()) return j.status();
    out.push_back(*std::move(j));
  }
  if (!s.status().ok()) return s.status();
  return out;
}

absl::StatusOr<std::vector<JobRecord>> SqliteJobStore::FailInterruptedJobs(
    std::string_view reason) {
  std::lock_guard<std::mutex> lock(*mu_);
  if (absl::Status st = Exec(db_, "BEGIN IMMEDIATE"); !st.ok()) return st;
  auto sweep = [&]() -> absl::StatusOr<std::vector<JobRecord>> {
    std::vector<JobRecord> open;
    {
      const std::string sql = absl::StrCat(
          "SELECT ", kColumns,
          " FROM jobs WHERE state IN ('queued', 'running') ORDER BY id");
      SqlStmt s(db_, sql.c_str());
      while (s.Step()) {
        absl::StatusOr<JobRecord> j = RowToJob(s);
        if (!j.ok()) return j.status();
        open.push_back(*std::move(j));
      }
      if (!s.status().ok()) return s.status();
    }
    SqlStmt u(db_,
              "UPDATE jobs SET state = 'failed', message = ?, "
              "updated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') WHERE id = ?");
    for (JobRecord& j : open) {
      j.message = absl::StrCat(Sv(reason), " ", Progress(j));
      j.state = JobState::kFailed;
      int64_t row = 0;
      ParseId(j.id, &row);
      u.Reset();
      u.Bind(1, j.message).Bind(2, row);
      if (absl::Status st = u.Run(); !st.ok()) return st;
    }
    return open;
  };
  absl::StatusOr<std::vector<JobRecord>> changed = sweep();
  absl::Status end = Exec(db_, changed.ok() ? "COMMIT" : "ROLLBACK");
  if (!changed.ok()) return changed.status();
  if (!end.ok()) return end;
  return changed;
}

}  // namespace toonstyle::store
