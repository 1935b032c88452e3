// SQLite result codes to absl::Status.
#include "core/store/sqlite_util.h"

#include "absl/strings/str_cat.h"
#include "core/store/strings.h"

namespace toonstyle::store {

absl::Status SqlError(sqlite3* db, int rc, std::string_view what) {
  const std::string msg =
      absl::StrCat("sqlite: ", Sv(what), ": ", sqlite3_errmsg(db), " (code ", rc, ")");
  switch (rc & 0xff) {
    case SQLITE_NOTADB:
    case SQLITE_CORRUPT:
      return absl::DataLossError(msg);
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return absl::UnavailableError(msg);
    case SQLITE_CONSTRAINT:
      return absl::FailedPreconditionError(msg);
    default:
      return absl::InternalError(msg);
  }
}

absl::Status Exec(sqlite3* db, const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &err);
  sqlite3_free(err);
  return rc == SQLITE_OK ? absl::OkStatus() : SqlError(db, rc, sql);
}

}  // namespace toonstyle::store
