// Multi-row INSERTs: rows are gathered and written `rows_per_statement` at a time, which is
// several times faster than one statement per row for the hundreds of thousands of face and
// voxel rows a stage writes (docs/CONVENTIONS.md: bulk rows, multi-row INSERT in one transaction).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "db/database.h"

namespace sg3d::db {

class BulkInsert {
 public:
  // `head` is "INSERT INTO t (a, b) VALUES" (from a .sql file); `tail` is appended after the
  // value groups (e.g. an ON CONFLICT clause). Each row binds `columns` values.
  BulkInsert(Database& db, std::string_view head, int columns, std::string_view tail = {},
             int rows_per_statement = 0);
  ~BulkInsert() noexcept(false);  // flushes: call Flush() yourself to see errors in order
  BulkInsert(const BulkInsert&) = delete;
  BulkInsert& operator=(const BulkInsert&) = delete;

  template <typename... Args>
  void Add(const Args&... args) {
    static_assert(sizeof...(Args) > 0);
    (values_.emplace_back(Value(args)), ...);
    if (++rows_ == rows_per_statement_) Write(full_);
  }
  void Flush();

 private:
  struct Cell {
    int kind;  // 0 null, 1 integer, 2 real, 3 text
    long long i = 0;
    double d = 0;
    std::string s;
  };
  static Cell Value(std::nullopt_t) { return {0, 0, 0, {}}; }
  static Cell Value(long long v) { return {1, v, 0, {}}; }
  static Cell Value(long v) { return {1, v, 0, {}}; }
  static Cell Value(int v) { return {1, v, 0, {}}; }
  static Cell Value(unsigned long v) { return {1, static_cast<long long>(v), 0, {}}; }
  static Cell Value(double v) { return {2, 0, v, {}}; }
  static Cell Value(const char* v) { return {3, 0, 0, v}; }
  static Cell Value(const std::string& v) { return {3, 0, 0, v}; }
  template <typename T>
  static Cell Value(const std::optional<T>& v) {
    return v ? Value(*v) : Value(std::nullopt);
  }
  std::string Sql(int rows) const;
  void Write(Statement& statement);

  Database& db_;
  std::string head_, tail_;
  int columns_, rows_per_statement_;
  Statement full_;
  std::vector<Cell> values_;
  int rows_ = 0;
};

}  // namespace sg3d::db
