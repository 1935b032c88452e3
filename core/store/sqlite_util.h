// Thin RAII helpers over the SQLite C API for the dataset store: a
// prepared statement that finalizes itself and keeps the first error, and
// result codes mapped to absl::Status (NOTADB/CORRUPT -> DataLoss, BUSY ->
// Unavailable, CONSTRAINT -> FailedPrecondition).
//
// Thread-safety: a SqlStmt belongs to one connection; use it under whatever
// serializes that connection (SqliteDatasetStore's mutex).
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/status.h"

namespace toonstyle::store {

// Status for SQLite result code `rc` on `db`, naming `what` was being done.
absl::Status SqlError(sqlite3* db, int rc, std::string_view what);

// Runs `sql` (possibly several statements) without results.
absl::Status Exec(sqlite3* db, const char* sql);

// A prepared statement, finalized on scope exit.
class SqlStmt {
 public:
  SqlStmt(sqlite3* db, const char* sql) : db_(db) {
    rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr);
  }
  ~SqlStmt() { sqlite3_finalize(s_); }
  SqlStmt(const SqlStmt&) = delete;
  SqlStmt& operator=(const SqlStmt&) = delete;

  absl::Status status() const {
    return rc_ == SQLITE_OK ? absl::OkStatus() : SqlError(db_, rc_, "prepare");
  }
  SqlStmt& Bind(int i, int64_t v) { return Check(sqlite3_bind_int64(s_, i, v)); }
  SqlStmt& Bind(int i, double v) { return Check(sqlite3_bind_double(s_, i, v)); }
  SqlStmt& Bind(int i, std::string_view v) {
    return Check(sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()),
                                   SQLITE_TRANSIENT));
  }
  SqlStmt& BindBlob(int i, std::string_view v) {
    return Check(sqlite3_bind_blob64(s_, i, v.empty() ? "" : v.data(),
                                     v.size(), SQLITE_TRANSIENT));
  }
  // True while a row is available; errors land in status().
  bool Step() {
    if (rc_ != SQLITE_OK && rc_ != SQLITE_ROW) return false;
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    rc_ = rc == SQLITE_DONE ? SQLITE_OK : rc;
    return false;
  }
  absl::Status Run() {  // a statement without result rows
    while (Step()) {
    }
    return rc_ == SQLITE_OK ? absl::OkStatus() : SqlError(db_, rc_, "step");
  }
  // Ready to bind and run again (bindings are overwritten by the caller).
  void Reset() {
    if (s_ != nullptr) sqlite3_reset(s_);
    if (s_ != nullptr) rc_ = SQLITE_OK;
  }
  int64_t Int(int c) const { return sqlite3_column_int64(s_, c); }
  double Double(int c) const { return sqlite3_column_double(s_, c); }
  std::string Text(int c) const {
    const unsigned char* t = sqlite3_column_text(s_, c);
    return t == nullptr ? std::string()
                        : std::string(reinterpret_cast<const char*>(t),
                                      sqlite3_column_bytes(s_, c));
  }
  std::string_view Blob(int c) const {
    const void* b = sqlite3_column_blob(s_, c);
    const int n = sqlite3_column_bytes(s_, c);
    return b == nullptr ? std::string_view()
                        : std::string_view(static_cast<const char*>(b), n);
  }

 private:
  SqlStmt& Check(int rc) {
    if (rc != SQLITE_OK && rc_ == SQLITE_OK) rc_ = rc;
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
  int rc_ = SQLITE_OK;
};

}  // namespace toonstyle::store
