// The database wrapper: owns the SQLite connection; statements are prepared once and bound,
// never spliced; every error carries sqlite3_errmsg and the file's path.
// sqlite3.h stays out of this header.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace sg3d::db {

struct BlobView {
  const void* data = nullptr;
  size_t size = 0;
};

class Database;

// A prepared statement. Parameters are numbered from 1, columns from 0.
class Statement {
 public:
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Resets the statement (after a previous run) and clears its bindings.
  Statement& Reset();

  Statement& Bind(int index, std::nullopt_t);
  Statement& Bind(int index, long long value);
  Statement& Bind(int index, int value) { return Bind(index, static_cast<long long>(value)); }
  Statement& Bind(int index, unsigned value) { return Bind(index, static_cast<long long>(value)); }
  Statement& Bind(int index, long value) { return Bind(index, static_cast<long long>(value)); }
  Statement& Bind(int index, unsigned long value) {
    return Bind(index, static_cast<long long>(value));
  }
  Statement& Bind(int index, double value);
  Statement& Bind(int index, std::string_view value);
  Statement& Bind(int index, const std::string& value) {
    return Bind(index, std::string_view(value));
  }
  Statement& Bind(int index, const char* value) { return Bind(index, std::string_view(value)); }
  Statement& Bind(int index, BlobView value);
  template <typename T>
  Statement& Bind(int index, const std::optional<T>& value) {
    return value ? Bind(index, *value) : Bind(index, std::nullopt);
  }

  // Reset, then bind the arguments to parameters 1..n.
  template <typename... Args>
  Statement& BindAll(const Args&... args) {
    Reset();
    int i = 0;
    (Bind(++i, args), ...);
    return *this;
  }

  // Steps once: true if a row is available, false when done. Throws on error.
  bool Step();
  // Binds, steps to completion and resets: for statements that return no rows.
  template <typename... Args>
  void Run(const Args&... args) {
    BindAll(args...);
    while (Step()) {
    }
    Reset();
  }

  bool IsNull(int column) const;
  int64_t Int(int column) const;
  double Double(int column) const;
  std::optional<double> OptDouble(int column) const;
  std::optional<int64_t> OptInt(int column) const;
  std::string Text(int column) const;
  BlobView Blob(int column) const;
  int ColumnCount() const;
  // The statement's parameters: the largest N of its ?N.
  int ParameterCount() const;
  bool has_statement() const { return stmt_ != nullptr; }
  // The statement's SQL text as prepared.
  std::string Sql() const;
  std::string ColumnName(int column) const;
  // SQLite's storage class of the column's value: 1 int, 2 float, 3 text, 4 blob, 5 null.
  int ColumnType(int column) const;

 private:
  friend class Database;
  Statement(Database* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  Database* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
};

// The application id every sg3d database carries (PRAGMA application_id; "SG3D" in ASCII).
inline constexpr int32_t kApplicationId = 0x53473344;

class Database {
 public:
  enum class Mode {
    kCreate,    // create the file if needed, migrate it (stages that write)
    kExisting,  // refuse a missing file; migrate an older schema (commands that write)
    kReadOnly,  // refuse a missing file; never write: no WAL switch, no migration (readers)
  };

  // Opens the database, turns on WAL and foreign keys, and migrates an older schema to the
  // current one in one transaction. Before it writes anything it refuses, with one line naming
  // the file and leaving it byte for byte as it was: a file that is not a database, a database
  // of another application (another application_id, or tables without sg3d's), and one of a
  // newer schema version, naming both versions.
  static std::unique_ptr<Database> Open(const std::string& path, Mode mode = Mode::kCreate);
  // Wraps a connection someone else owns (the host connection SQLite hands the query layer's
  // virtual tables and functions): no pragma is set, nothing is migrated, and the connection
  // stays open when the wrapper dies. Refuses, naming `name`, a database that is not sg3d's or
  // whose schema is newer than this build's.
  static std::unique_ptr<Database> Borrow(sqlite3* handle, std::string name);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::string& path() const { return path_; }
  int SchemaVersion();

  Statement Prepare(std::string_view sql);
  // Prepares the first statement of a script and sets `*used` to the characters it took; the
  // statement is empty (has_statement() false) when only blanks and comments were left.
  Statement PrepareFirst(std::string_view sql, size_t* used);
  // Runs one or more statements without parameters (DDL, migrations).
  void Exec(std::string_view sql);
  // Runs each statement of a script in turn, each bound to those of `args` it names (?1..?N).
  template <typename... Args>
  void RunScript(std::string_view sql, const Args&... args);
  int64_t LastInsertRowId() const;
  // Rows changed by this connection since it opened, triggers included (total_changes64), and by
  // its latest INSERT, UPDATE or DELETE alone (changes64).
  int64_t TotalChanges() const;
  int64_t Changes() const;
  // PRAGMA data_version: changes whenever another connection commits to the file.
  int64_t DataVersion();
  // The connection itself, for registering the query layer's SQL functions on it
  // (query/extension.h); everything else goes through Prepare and Exec.
  sqlite3* RawHandle() const { return handle_; }

  // Throws sg3d::Error "<path>: <what>: <sqlite3_errmsg>".
  [[noreturn]] void Throw(const std::string& what) const;

 private:
  Database(std::string path, sqlite3* handle, bool owned)
      : path_(std::move(path)), handle_(handle), owned_(owned) {}
  // Reads the header's identity and version; throws for a file that is not sg3d's or is too new.
  // Returns the schema version to migrate from (0 for a new file).
  int CheckIdentity();
  void EnableWal();
  void Migrate(int from_version);

  std::string path_;
  sqlite3* handle_ = nullptr;
  bool owned_ = true;
};

template <typename... Args>
void Database::RunScript(std::string_view sql, const Args&... args) {
  for (;;) {
    size_t used = 0;
    Statement s = PrepareFirst(sql, &used);
    sql.remove_prefix(used);
    if (!s.has_statement()) return;
    const int n = s.ParameterCount();
    int i = 0;
    ((++i <= n ? (void)s.Bind(i, args) : (void)0), ...);
    while (s.Step()) {
    }
  }
}

// BEGIN IMMEDIATE on construction; ROLLBACK on destruction unless committed. Inside another
// transaction of the connection it is a savepoint instead (RELEASE on commit, ROLLBACK TO on
// destruction), so that a change and the stages it reruns commit or fail as one (sg3d merge).
class Transaction {
 public:
  explicit Transaction(Database& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void Commit();

 private:
  Database& db_;
  bool nested_ = false;
  bool done_ = false;
};

// The schema version this build writes (the number of the newest migration).
int LatestSchemaVersion();
// The oldest schema a read-only open reads as it is: migration 3 changed only the header.
inline constexpr int kOldestReadableSchema = 2;

}  // namespace sg3d::db
