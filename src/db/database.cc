#include "db/database.h"

// The loadable query module compiles this file against the host's API table (every sqlite3_*
// call then goes through sqlite3_api, set by the module's entry point); everything else links
// libsqlite3 directly.
#ifdef SG3D_SQLITE_EXTENSION
#include <sqlite3ext.h>
SQLITE_EXTENSION_INIT3
#else
#include <sqlite3.h>
#endif

#include <cstdio>
#include <filesystem>

#include "db/migrations.h"
#include "sql/db_sql.h"
#include "util/error.h"

namespace sg3d::db {

// --- Statement -------------------------------------------------------------------------------

Statement::Statement(Statement&& other) noexcept : db_(other.db_), stmt_(other.stmt_) {
  other.stmt_ = nullptr;
}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    if (stmt_) sqlite3_finalize(stmt_);
    db_ = other.db_;
    stmt_ = other.stmt_;
    other.stmt_ = nullptr;
  }
  return *this;
}

Statement::~Statement() {
  if (stmt_) sqlite3_finalize(stmt_);
}

Statement& Statement::Reset() {
  sqlite3_reset(stmt_);  // its return code repeats the last step's, already reported
  sqlite3_clear_bindings(stmt_);
  return *this;
}

#define SG3D_BIND(call)                                                                    \
  do {                                                                                     \
    if ((call) != SQLITE_OK) db_->Throw("cannot bind parameter " + std::to_string(index)); \
  } while (0)

Statement& Statement::Bind(int index, std::nullopt_t) {
  SG3D_BIND(sqlite3_bind_null(stmt_, index));
  return *this;
}
Statement& Statement::Bind(int index, long long value) {
  SG3D_BIND(sqlite3_bind_int64(stmt_, index, value));
  return *this;
}
Statement& Statement::Bind(int index, double value) {
  SG3D_BIND(sqlite3_bind_double(stmt_, index, value));
  return *this;
}
Statement& Statement::Bind(int index, std::string_view value) {
  SG3D_BIND(
      sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT, SQLITE_UTF8));
  return *this;
}
Statement& Statement::Bind(int index, BlobView value) {
  SG3D_BIND(sqlite3_bind_blob64(stmt_, index, value.data ? value.data : "", value.size,
                                SQLITE_TRANSIENT));
  return *this;
}
#undef SG3D_BIND

bool Statement::Step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string sql = sqlite3_sql(stmt_) ? sqlite3_sql(stmt_) : "";
  db_->Throw("statement failed (" + sql.substr(0, 60) + (sql.size() > 60 ? "…" : "") + ")");
}

bool Statement::IsNull(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }
int64_t Statement::Int(int c) const { return sqlite3_column_int64(stmt_, c); }
double Statement::Double(int c) const { return sqlite3_column_double(stmt_, c); }
std::optional<double> Statement::OptDouble(int c) const {
  if (IsNull(c)) return std::nullopt;
  return Double(c);
}
std::optional<int64_t> Statement::OptInt(int c) const {
  if (IsNull(c)) return std::nullopt;
  return Int(c);
}
std::string Statement::Text(int c) const {
  const auto* p = sqlite3_column_text(stmt_, c);
  return p ? std::string(reinterpret_cast<const char*>(p),
                         static_cast<size_t>(sqlite3_column_bytes(stmt_, c)))
           : std::string();
}
BlobView Statement::Blob(int c) const {
  BlobView b;
  b.data = sqlite3_column_blob(stmt_, c);
  b.size = static_cast<size_t>(sqlite3_column_bytes(stmt_, c));
  return b;
}
int Statement::ColumnCount() const { return sqlite3_column_count(stmt_); }
int Statement::ParameterCount() const { return sqlite3_bind_parameter_count(stmt_); }
std::string Statement::Sql() const {
  const char* s = stmt_ ? sqlite3_sql(stmt_) : nullptr;
  return s ? s : "";
}
std::string Statement::ColumnName(int c) const { return sqlite3_column_name(stmt_, c); }
int Statement::ColumnType(int c) const { return sqlite3_column_type(stmt_, c); }

// --- Database --------------------------------------------------------------------------------

std::unique_ptr<Database> Database::Open(const std::string& path, Mode mode) {
  if (mode == Mode::kExisting && !std::filesystem::exists(path)) {
    Fail(path, ": no such database file");
  }
  sqlite3* handle = nullptr;
  const int flags = mode == Mode::kReadOnly
                        ? SQLITE_OPEN_READONLY
                        : SQLITE_OPEN_READWRITE | (mode == Mode::kCreate ? SQLITE_OPEN_CREATE : 0);
  const int rc = sqlite3_open_v2(path.c_str(), &handle, flags, nullptr);
  std::unique_ptr<Database> db(new Database(path, handle, true));
  if (rc != SQLITE_OK) {
    if (!handle) Fail(path, ": cannot open database: out of memory");
    db->Throw("cannot open database");
  }
  sqlite3_extended_result_codes(handle, 1);
  sqlite3_busy_timeout(handle, 5000);
  // Reads only: the first read tells whether the file is a database, and whose.
  const int version = db->CheckIdentity();
  if (mode == Mode::kReadOnly) {
    if (version == 0) Fail(path, ": not an sg3d database (it is empty)");
    if (version < kOldestReadableSchema) {
      Fail(path, ": schema version ", version, " is older than this sg3d reads without upgrading (",
           LatestSchemaVersion(), "): run `sg3d migrate ", path, "` once");
    }
    return db;
  }
  db->Exec("PRAGMA foreign_keys = ON");
  db->EnableWal();
  db->Migrate(version);
  return db;
}

void Database::EnableWal() {
  // Switching to WAL needs the file to itself, and SQLite answers BUSY at once rather than
  // calling the busy handler: two processes creating one database would see "database is
  // locked". Wait for the other as the busy timeout would (5 s).
  for (int waited_ms = 0;; waited_ms += 10) {
    const int rc = sqlite3_exec(handle_, "PRAGMA journal_mode = WAL", nullptr, nullptr, nullptr);
    if (rc == SQLITE_OK) return;
    if ((rc & 0xff) == SQLITE_READONLY) {
      Fail(path_, ": cannot write to the database (the file or its folder is read-only)");
    }
    if ((rc & 0xff) != SQLITE_BUSY || waited_ms >= 5000) Throw("cannot switch to WAL");
    sqlite3_sleep(10);
  }
}

std::unique_ptr<Database> Database::Borrow(sqlite3* handle, std::string name) {
  SG3D_CHECK(handle, "no connection to borrow");
  std::unique_ptr<Database> db(new Database(std::move(name), handle, false));
  db->CheckIdentity();
  return db;
}

Database::~Database() {
  if (handle_ && owned_) sqlite3_close_v2(handle_);
}

void Database::Throw(const std::string& what) const {
  // A snapshot that another process's commit made stale cannot become a write transaction:
  // SQLite says so at once, without waiting (a read left open before a write; a bug here).
  if (handle_ && sqlite3_extended_errcode(handle_) == SQLITE_BUSY_SNAPSHOT) {
    Fail(path_, ": ", what, ": ", sqlite3_errmsg(handle_),
         " (another process wrote to it while this one was reading; try again)");
  }
  if (handle_ && (sqlite3_extended_errcode(handle_) & 0xff) == SQLITE_BUSY) {
    Fail(path_, ": ", what, ": ", sqlite3_errmsg(handle_),
         " (another process — a build, sg3d set, a shell in a transaction — has been writing to it "
         "for over 5 s; try again when it is done)");
  }
  Fail(path_, ": ", what, ": ", handle_ ? sqlite3_errmsg(handle_) : "no connection");
}

Statement Database::Prepare(std::string_view sql) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v3(handle_, sql.data(), static_cast<int>(sql.size()),
                         SQLITE_PREPARE_PERSISTENT, &stmt, nullptr) != SQLITE_OK) {
    Throw("cannot prepare statement (" + std::string(sql.substr(0, 60)) + ")");
  }
  return Statement(this, stmt);
}

Statement Database::PrepareFirst(std::string_view sql, size_t* used) {
  sqlite3_stmt* stmt = nullptr;
  const char* tail = nullptr;
  if (sqlite3_prepare_v2(handle_, sql.data(), static_cast<int>(sql.size()), &stmt, &tail) !=
      SQLITE_OK) {
    Throw("cannot prepare statement (" + std::string(sql.substr(0, 60)) + ")");
  }
  *used = tail ? static_cast<size_t>(tail - sql.data()) : sql.size();
  return Statement(this, stmt);
}

void Database::Exec(std::string_view sql) {
  const std::string text(sql);
  if (sqlite3_exec(handle_, text.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
    Throw("cannot execute SQL");
  }
}

int64_t Database::LastInsertRowId() const { return sqlite3_last_insert_rowid(handle_); }
int64_t Database::TotalChanges() const { return sqlite3_total_changes64(handle_); }
int64_t Database::Changes() const { return sqlite3_changes64(handle_); }

int64_t Database::DataVersion() {
  Statement s = Prepare("PRAGMA data_version");
  s.Step();
  return s.Int(0);
}

int Database::SchemaVersion() {
  Statement s = Prepare("PRAGMA user_version");
  s.Step();
  return static_cast<int>(s.Int(0));
}

int Database::CheckIdentity() {
  int64_t application_id = 0;
  {
    Statement s = Prepare("PRAGMA application_id");
    s.Step();  // the first read of the file: "file is not a database" surfaces here
    application_id = s.Int(0);
  }
  const int version = SchemaVersion();
  const int latest = LatestSchemaVersion();
  if (application_id != 0 && application_id != kApplicationId) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%08llx", static_cast<unsigned long long>(application_id));
    Fail(path_, ": not an sg3d database (application_id ", hex, " is another application's)");
  }
  if (version > latest) {
    Fail(path_, ": schema version ", version, " is newer than this sg3d (", SoftwareVersion(),
         ") supports (", latest, "); use a newer sg3d");
  }
  if (application_id == kApplicationId) return version;
  // No identity: a new file, or one written before migration 3, recognised by its own tables.
  Statement s = Prepare(sql::kCountUserTables);
  s.Step();
  const int64_t tables = s.Int(0);
  if (tables == 0) return version;  // empty: every migration applies (an empty file stays so)
  if (version == 0) Fail(path_, ": not an sg3d database (it has tables but user_version 0)");
  Statement t = Prepare(sql::kCountSg3dSignatureTables);
  t.Step();
  if (t.Int(0) != 4) {
    Fail(path_, ": not an sg3d database (user_version ", version,
         " but no sg3d application_id and none of sg3d's tables)");
  }
  return version;
}

void Database::Migrate(int version) {
  const int latest = LatestSchemaVersion();
  if (version == latest) return;
  Transaction txn(*this);
  // Another process may have migrated the file between the first look and this write lock
  // (two creators of one new database): look again, under the lock.
  version = CheckIdentity();
  if (version == latest) return;
  for (const Migration& m : Migrations()) {
    if (m.version <= version) continue;
    try {
      Exec(m.sql);
    } catch (const Error& e) {
      Fail(path_, ": migration ", m.version, " (", m.name, ") failed: ", e.what());
    }
  }
  Exec("PRAGMA user_version = " + std::to_string(latest));  // a pragma takes no parameters
  txn.Commit();
}

// --- Transaction -----------------------------------------------------------------------------

Transaction::Transaction(Database& db)
    : db_(db), nested_(sqlite3_get_autocommit(db.RawHandle()) == 0) {
  db_.Exec(nested_ ? "SAVEPOINT sg3d_nested" : "BEGIN IMMEDIATE");
}

Transaction::~Transaction() {
  if (!done_) {
    try {
      db_.Exec(nested_ ? "ROLLBACK TO sg3d_nested; RELEASE sg3d_nested" : "ROLLBACK");
    } catch (...) {
      // Nothing to do: the connection rolls back on close anyway.
    }
  }
}

void Transaction::Commit() {
  db_.Exec(nested_ ? "RELEASE sg3d_nested" : "COMMIT");
  done_ = true;
}

}  // namespace sg3d::db
