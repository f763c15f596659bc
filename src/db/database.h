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
  std::string ColumnName(int column) const;
  // SQLite's storage class of the column's value: 1 int, 2 float, 3 text, 4 blob, 5 null.
  int ColumnType(int column) const;

 private:
  friend class Database;
  Statement(Database* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  Database* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
};

class Database {
 public:
  enum class Mode {
    kCreate,    // create the file if needed (stages that write)
    kExisting,  // refuse a missing file (readers)
  };

  // Opens the database, turns on WAL and foreign keys, and migrates an older schema to the
  // current one in one transaction. Refuses a file that is not a database, a database of
  // another application, and one of a newer schema version, naming both versions.
  static std::unique_ptr<Database> Open(const std::string& path, Mode mode = Mode::kCreate);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::string& path() const { return path_; }
  int SchemaVersion();

  Statement Prepare(std::string_view sql);
  // Runs one or more statements without parameters (DDL, migrations).
  void Exec(std::string_view sql);
  int64_t LastInsertRowId() const;
  int64_t TotalChanges() const;
  // The connection itself, for registering the query layer's SQL functions on it
  // (query/extension.h); everything else goes through Prepare and Exec.
  sqlite3* RawHandle() const { return handle_; }

  // Throws sg3d::Error "<path>: <what>: <sqlite3_errmsg>".
  [[noreturn]] void Throw(const std::string& what) const;

 private:
  Database(std::string path, sqlite3* handle) : path_(std::move(path)), handle_(handle) {}
  void Migrate();

  std::string path_;
  sqlite3* handle_ = nullptr;
};

// BEGIN IMMEDIATE on construction; ROLLBACK on destruction unless committed. One writer
// transaction at a time per connection (no nesting).
class Transaction {
 public:
  explicit Transaction(Database& db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void Commit();

 private:
  Database& db_;
  bool done_ = false;
};

// The schema version this build writes (the number of the newest migration).
int LatestSchemaVersion();

}  // namespace sg3d::db
