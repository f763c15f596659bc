#include "db/table_text.h"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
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

std::string FormatRecord(Statement& s) {
  if (!s.Step()) return "";
  size_t width = 0;
  for (int c = 0; c < s.ColumnCount(); ++c) width = std::max(width, s.ColumnName(c).size());
  std::string out;
  for (int c = 0; c < s.ColumnCount(); ++c) {
    if (s.ColumnType(c) == 5) continue;
    const std::string name = s.ColumnName(c);
    out += "  " + name + ":" + std::string(width - name.size() + 1, ' ') + Cell(s, c) + "\n";
  }
  return out;
}

std::string FormatJson(Statement& s) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  while (s.Step()) {
    nlohmann::ordered_json row = nlohmann::ordered_json::object();
    for (int c = 0; c < s.ColumnCount(); ++c) {
      const std::string name = s.ColumnName(c);
      switch (s.ColumnType(c)) {
        case 1:
          row[name] = s.Int(c);
          break;
        case 2:
          row[name] = s.Double(c);
          break;
        case 4:
          row[name] = "<blob " + std::to_string(s.Blob(c).size) + " B>";
          break;
        case 5:
          row[name] = nullptr;
          break;
        default:
          row[name] = s.Text(c);
          break;
      }
    }
    rows.push_back(std::move(row));
  }
  return rows.dump(2);
}

}  // namespace sg3d::db
