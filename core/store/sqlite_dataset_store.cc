// SQLite implementation of DatasetStore.
//
// Schema (user_version 2): datasets(id, name UNIQUE, created_at) and
// sequences(id AUTOINCREMENT, dataset_id, the SkeletonSequence metadata
// columns, num_frames, points_cols, confidence_rows/cols, points BLOB,
// confidence BLOB); version 2 adds the jobs table (sqlite_job_store.h), and
// a version 1 file is migrated on open. BLOBs are row-major little-endian doubles (blob.h), so
// NaN bit patterns round-trip. One connection behind a mutex: SQLite's own
// per-connection serialization would give no more parallelism.
#include <sqlite3.h>

#include <mutex>

#include "absl/strings/str_cat.h"
#include "core/store/blob.h"
#include "core/store/dataset_store.h"
#include "core/store/names.h"
#include "core/store/sqlite_job_store.h"
#include "core/store/sqlite_util.h"
#include "core/store/strings.h"

namespace toonstyle::store {
namespace {

constexpr int kSchemaVersion = 2;

constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE datasets(
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')));
CREATE TABLE sequences(
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  dataset_id INTEGER NOT NULL REFERENCES datasets(id) ON DELETE CASCADE,
  character TEXT NOT NULL,
  motion_class TEXT NOT NULL,
  fps REAL NOT NULL,
  space INTEGER NOT NULL,
  unit TEXT NOT NULL,
  image_width INTEGER NOT NULL,
  image_height INTEGER NOT NULL,
  num_frames INTEGER NOT NULL,
  points_cols INTEGER NOT NULL,
  confidence_rows INTEGER NOT NULL,
  confidence_cols INTEGER NOT NULL,
  points BLOB NOT NULL,
  confidence BLOB NOT NULL);
CREATE INDEX sequences_by_dataset ON sequences(dataset_id, id);
)sql";

class SqliteDatasetStore final : public DatasetStore {
 public:
  explicit SqliteDatasetStore(sqlite3* db) : db_(db), jobs_(db, &mu_) {}
  ~SqliteDatasetStore() override { sqlite3_close_v2(db_); }

  absl::Status Init(const std::filesystem::path& file) {
    sqlite3_busy_timeout(db_, 5000);
    absl::Status st = Exec(db_, "PRAGMA journal_mode=WAL");
    if (!st.ok()) {
      return absl::Status(st.code(), absl::StrCat("'", file.string(), "': ",
                                                  st.message()));
    }
    if (st = Exec(db_, "PRAGMA foreign_keys=ON"); !st.ok()) return st;
    if (st = Exec(db_, "BEGIN IMMEDIATE"); !st.ok()) return st;
    st = CreateSchemaInTransaction(file);
    absl::Status end = Exec(db_, st.ok() ? "COMMIT" : "ROLLBACK");
    return st.ok() ? end : st;
  }

  absl::Status CreateDataset(std::string_view name) override {
    if (absl::Status st = ValidateName("dataset name", name); !st.ok()) return st;
    std::lock_guard<std::mutex> lock(mu_);
    if (FindDataset(name).ok()) {
      return absl::AlreadyExistsError(
          absl::StrCat("dataset '", Sv(name), "' already exists"));
    }
    SqlStmt s(db_, "INSERT INTO datasets(name) VALUES(?)");
    s.Bind(1, name);
    return s.Run();
  }

  absl::StatusOr<std::vector<int64_t>> AddSequences(
      std::string_view dataset, const std::vector<SkeletonSequence>& seqs,
      bool create_if_missing) override {
    if (absl::Status st = ValidateName("dataset name", dataset); !st.ok()) {
      return st;
    }
    for (size_t i = 0; i < seqs.size(); ++i) {
      absl::Status st = ValidateSequenceForStore(seqs[i], static_cast<int>(i));
      if (!st.ok()) return st;
    }
    std::lock_guard<std::mutex> lock(mu_);
    if (absl::Status st = Exec(db_, "BEGIN IMMEDIATE"); !st.ok()) return st;
    absl::StatusOr<std::vector<int64_t>> ids =
        AddInTransaction(dataset, seqs, create_if_missing);
    absl::Status end = Exec(db_, ids.ok() ? "COMMIT" : "ROLLBACK");
    if (!ids.ok()) return ids.status();
    if (!end.ok()) return end;
    return ids;
  }

  absl::StatusOr<std::vector<DatasetInfo>> ListDatasets() const override {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<std::string> names;
    {
      SqlStmt s(db_, "SELECT name FROM datasets ORDER BY name");
      while (s.Step()) names.push_back(s.Text(0));
      if (!s.status().ok()) return s.status();
    }
    std::vector<DatasetInfo> out;
    for (const std::string& n : names) {
      absl::StatusOr<DatasetInfo> info = InfoLocked(n);
      if (!info.ok()) return info.status();
      out.push_back(*std::move(info));
    }
    return out;
  }

  absl::StatusOr<DatasetInfo> GetDataset(std::string_view name) const override {
    if (absl::Status st = ValidateName("dataset name", name); !st.ok()) return st;
    std::lock_guard<std::mutex> lock(mu_);
    return InfoLocked(name);
  }

  absl::StatusOr<std::vector<SequenceSummary>> ListSequences(
      std::string_view dataset) const override {
    if (absl::Status st = ValidateName("dataset name", dataset); !st.ok()) {
      return st;
    }
    std::lock_guard<std::mutex> lock(mu_);
    absl::StatusOr<int64_t> id = FindDataset(dataset);
    if (!id.ok()) return id.status();
    SqlStmt s(db_,
           "SELECT id, character, motion_class, num_frames, fps FROM sequences "
           "WHERE dataset_id = ? ORDER BY id");
    s.Bind(1, *id);
    std::vector<SequenceSummary> out;
    while (s.Step()) {
      out.push_back({s.Int(0), s.Text(1), s.Text(2),
                     static_cast<int>(s.Int(3)), s.Double(4)});
    }
    if (!s.status().ok()) return s.status();
    return out;
  }

  absl::StatusOr<std::vector<SkeletonSequence>> LoadSequences(
      std::string_view dataset) const override {
    if (absl::Status st = ValidateName("dataset name", dataset); !st.ok()) {
      return st;
    }
    std::lock_guard<std::mutex> lock(mu_);
    absl::StatusOr<int64_t> id = FindDataset(dataset);
    if (!id.ok()) return id.status();
    SqlStmt s(db_,
           "SELECT id, character, motion_class, fps, space, unit, image_width, "
           "image_height, num_frames, points_cols, confidence_rows, "
           "confidence_cols, points, confidence FROM sequences "
           "WHERE dataset_id = ? ORDER BY id");
    s.Bind(1, *id);
    std::vector<SkeletonSequence> out;
    while (s.Step()) {
      absl::StatusOr<SkeletonSequence> seq = RowToSequence(s, dataset);
      if (!seq.ok()) return seq.status();
      out.push_back(*std::move(seq));
    }
    if (!s.status().ok()) return s.status();
    return out;
  }

  absl::Status DeleteDataset(std::string_view name) override {
    if (absl::Status st = ValidateName("dataset name", name); !st.ok()) return st;
    std::lock_guard<std::mutex> lock(mu_);
    absl::StatusOr<int64_t> id = FindDataset(name);
    if (!id.ok()) return id.status();
    if (absl::Status st = Exec(db_, "BEGIN IMMEDIATE"); !st.ok()) return st;
    SqlStmt seqs(db_, "DELETE FROM sequences WHERE dataset_id = ?");
    absl::Status st = seqs.Bind(1, *id).Run();
    if (st.ok()) {
      SqlStmt ds(db_, "DELETE FROM datasets WHERE id = ?");
      st = ds.Bind(1, *id).Run();
    }
    absl::Status end = Exec(db_, st.ok() ? "COMMIT" : "ROLLBACK");
    return st.ok() ? end : st;
  }

  JobStore& jobs() override { return jobs_; }

 private:
  absl::Status CreateSchemaInTransaction(const std::filesystem::path& file) {
    int64_t version = 0;
    {
      SqlStmt s(db_, "PRAGMA user_version");
      if (s.Step()) version = s.Int(0);
      if (!s.status().ok()) return s.status();
    }
    if (version == kSchemaVersion) return absl::OkStatus();
    if (version < 0 || version > kSchemaVersion) {
      return absl::FailedPreconditionError(absl::StrCat(
          "'", file.string(), "' has dataset schema version ", version,
          "; this build understands ", kSchemaVersion));
    }
    if (version == 0) {
      if (absl::Status st = Exec(db_, kSchemaV1); !st.ok()) return st;
    }
    // 1 -> 2: the training jobs.
    if (absl::Status st = Exec(db_, kSqliteJobsSchema); !st.ok()) return st;
    return Exec(db_, "PRAGMA user_version = 2");
  }

  absl::StatusOr<int64_t> FindDataset(std::string_view name) const {
    SqlStmt s(db_, "SELECT id FROM datasets WHERE name = ?");
    s.Bind(1, name);
    if (s.Step()) return s.Int(0);
    if (!s.status().ok()) return s.status();
    return absl::NotFoundError(absl::StrCat("unknown dataset '", Sv(name), "'"));
  }

  absl::StatusOr<DatasetInfo> InfoLocked(std::string_view name) const {
    absl::StatusOr<int64_t> id = FindDataset(name);
    if (!id.ok()) return id.status();
    DatasetInfo info;
    info.name = std::string(name);
    {
      SqlStmt s(db_, "SELECT COUNT(*), COALESCE(SUM(num_frames), 0) "
                  "FROM sequences WHERE dataset_id = ?");
      s.Bind(1, *id);
      if (s.Step()) {
        info.num_sequences = static_cast<int>(s.Int(0));
        info.num_frames = s.Int(1);
      }
      if (!s.status().ok()) return s.status();
    }
    // BINARY collation orders like std::string's operator<.
    for (auto [column, dest] :
         {std::pair{"character", &info.characters},
          std::pair{"motion_class", &info.motion_classes}}) {
      const std::string sql = absl::StrCat("SELECT DISTINCT ", column,
                                           " FROM sequences WHERE dataset_id "
                                           "= ? ORDER BY ", column);
      SqlStmt s(db_, sql.c_str());
      s.Bind(1, *id);
      while (s.Step()) dest->push_back(s.Text(0));
      if (!s.status().ok()) return s.status();
    }
    return info;
  }

  absl::StatusOr<std::vector<int64_t>> AddInTransaction(
      std::string_view dataset, const std::vector<SkeletonSequence>& seqs,
      bool create_if_missing) {
    absl::StatusOr<int64_t> id = FindDataset(dataset);
    if (!id.ok() && absl::IsNotFound(id.status()) && create_if_missing) {
      SqlStmt s(db_, "INSERT INTO datasets(name) VALUES(?)");
      if (absl::Status st = s.Bind(1, dataset).Run(); !st.ok()) return st;
      id = sqlite3_last_insert_rowid(db_);
    }
    if (!id.ok()) return id.status();
    SqlStmt s(db_,
           "INSERT INTO sequences(dataset_id, character, motion_class, fps, "
           "space, unit, image_width, image_height, num_frames, points_cols, "
           "confidence_rows, confidence_cols, points, confidence) "
           "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    if (!s.status().ok()) return s.status();
    std::vector<int64_t> ids;
    for (const SkeletonSequence& q : seqs) {
      s.Reset();
      s.Bind(1, *id).Bind(2, q.character).Bind(3, q.motion_class);
      s.Bind(4, q.fps).Bind(5, int64_t{static_cast<int>(q.space)});
      s.Bind(6, q.unit).Bind(7, int64_t{q.image_width});
      s.Bind(8, int64_t{q.image_height});
      s.Bind(9, int64_t{q.points.rows()}).Bind(10, int64_t{q.points.cols()});
      s.Bind(11, int64_t{q.confidence.rows()});
      s.Bind(12, int64_t{q.confidence.cols()});
      s.BindBlob(13, EncodeDoublesLE(q.points));
      s.BindBlob(14, EncodeDoublesLE(q.confidence));
      if (absl::Status st = s.Run(); !st.ok()) return st;
      ids.push_back(sqlite3_last_insert_rowid(db_));
    }
    return ids;
  }

  static absl::StatusOr<SkeletonSequence> RowToSequence(
      const SqlStmt& s, std::string_view dataset) {
    const int64_t row = s.Int(0);
    auto loss = [&](std::string_view what) {
      return absl::DataLossError(absl::StrCat("dataset '", Sv(dataset),
                                              "' sequence row id ", row, ": ",
                                              Sv(what)));
    };
    SkeletonSequence q;
    q.character = s.Text(1);
    q.motion_class = s.Text(2);
    q.fps = s.Double(3);
    const int64_t space = s.Int(4);
    if (space < 0 || space > 2) return loss(absl::StrCat("space ", space));
    q.space = static_cast<CoordinateSpace>(space);
    q.unit = s.Text(5);
    q.image_width = static_cast<int>(s.Int(6));
    q.image_height = static_cast<int>(s.Int(7));
    const int64_t dims[4] = {s.Int(8), s.Int(9), s.Int(10), s.Int(11)};
    for (int64_t d : dims) {
      if (d < 0 || d > (int64_t{1} << 31)) {
        return loss(absl::StrCat("absurd matrix dimension ", d));
      }
    }
    const std::string_view points = s.Blob(12);
    const std::string_view conf = s.Blob(13);
    const uint64_t want_p = static_cast<uint64_t>(dims[0]) * dims[1] * 8;
    const uint64_t want_c = static_cast<uint64_t>(dims[2]) * dims[3] * 8;
    if (points.size() != want_p) {
      return loss(absl::StrCat("points blob has ", points.size(),
                               " bytes, expected ", want_p, " (", dims[0],
                               " by ", dims[1], " doubles)"));
    }
    if (conf.size() != want_c) {
      return loss(absl::StrCat("confidence blob has ", conf.size(),
                               " bytes, expected ", want_c, " (", dims[2],
                               " by ", dims[3], " doubles)"));
    }
    q.points = DecodeDoublesLE(points, dims[0], dims[1]);
    q.confidence = DecodeDoublesLE(conf, dims[2], dims[3]);
    return q;
  }

  sqlite3* db_;
  mutable std::mutex mu_;  // serializes all use of db_ (jobs_ too)
  SqliteJobStore jobs_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<DatasetStore>> OpenSqliteDatasetStore(
    const std::filesystem::path& db_file) {
  std::error_code ec;
  if (db_file.has_parent_path()) {
    std::filesystem::create_directories(db_file.parent_path(), ec);
  }
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(
      db_file.c_str(), &db,
      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
      nullptr);
  if (rc != SQLITE_OK) {
    absl::Status st = SqlError(db, rc, absl::StrCat("open '", db_file.string(), "'"));
    sqlite3_close_v2(db);
    return st;
  }
  auto store = std::make_unique<SqliteDatasetStore>(db);
  if (absl::Status st = store->Init(db_file); !st.ok()) return st;
  return store;
}

}  // namespace toonstyle::store
