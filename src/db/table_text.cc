#include "db/table_text.h"

#include <algorithm>
#include <cstdio>
#include <vector>

namespace sg3d::db {

namespace {

std::string Cell(Statement& s, int c) {
  switch (s.ColumnType(c)) {
    case 1:
      return std::to_string(s.Int(c));
    case 2: {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.3f", s.Double(c));
      std::string t = buf;
      while (t.back() == '0') t.pop_back();  // 2.500 → 2.5, 3.000 → 3.
      if (t.back() == '.') t.pop_back();
      return t;
    }
    case 4:
      return "<blob " + std::to_string(s.Blob(c).size) + " B>";
    case 5:
      return "NULL";
    default:
      return s.Text(c);
  }
}

}  // namespace

std::string FormatTable(Statement& s, size_t max_rows) {
  const int n = s.ColumnCount();
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> header;
  for (int c = 0; c < n; ++c) header.push_back(s.ColumnName(c));
  size_t total = 0;
  while (s.Step()) {
    if (++total > max_rows) continue;
    std::vector<std::string> row;
    for (int c = 0; c < n; ++c) row.push_back(Cell(s, c));
    rows.push_back(std::move(row));
  }
  std::vector<size_t> width(n);
  for (int c = 0; c < n; ++c) {
    width[c] = header[c].size();
    for (const auto& r : rows) width[c] = std::max(width[c], r[c].size());
  }
  std::string out;
  auto line = [&](const std::vector<std::string>& r) {
    for (int c = 0; c < n; ++c) {
      out += r[c];
      if (c + 1 < n) out += std::string(width[c] - r[c].size() + 2, ' ');
    }
    out += "\n";
  };
  line(header);
  std::vector<std::string> rule;
  for (int c = 0; c < n; ++c) rule.push_back(std::string(width[c], '-'));
  line(rule);
  for (const auto& r : rows) line(r);
  if (total > max_rows) out += "... " + std::to_string(total - max_rows) + " more rows\n";
  if (total == 0) out += "(no rows)\n";
  return out;
}

}  // namespace sg3d::db
