#include "db/bulk_insert.h"

#include <exception>

namespace sg3d::db {

namespace {
constexpr int kMaxParameters = 999;  // SQLite's default SQLITE_MAX_VARIABLE_NUMBER floor
}

BulkInsert::BulkInsert(Database& db, std::string_view head, int columns, std::string_view tail,
                       int rows_per_statement)
    : db_(db),
      head_(head),
      tail_(tail),
      columns_(columns),
      rows_per_statement_(rows_per_statement > 0 ? rows_per_statement : kMaxParameters / columns),
      full_(db.Prepare(Sql(rows_per_statement_))) {}

BulkInsert::~BulkInsert() noexcept(false) {
  if (std::uncaught_exceptions() == 0) Flush();
}

std::string BulkInsert::Sql(int rows) const {
  std::string group = "(";
  for (int c = 0; c < columns_; ++c) group += c ? ", ?" : "?";
  group += ")";
  std::string s = head_;
  for (int r = 0; r < rows; ++r) s += (r ? ", " : " ") + group;
  return s + " " + tail_;
}

void BulkInsert::Flush() {
  if (rows_ == 0) return;
  Statement tail = db_.Prepare(Sql(rows_));
  Write(tail);
}

void BulkInsert::Write(Statement& st) {
  st.Reset();
  int p = 0;
  for (const Cell& c : values_) {
    ++p;
    switch (c.kind) {
      case 0:
        st.Bind(p, std::nullopt);
        break;
      case 1:
        st.Bind(p, c.i);
        break;
      case 2:
        st.Bind(p, c.d);
        break;
      default:
        st.Bind(p, c.s);
        break;
    }
  }
  while (st.Step()) {
  }
  values_.clear();
  rows_ = 0;
}

}  // namespace sg3d::db
