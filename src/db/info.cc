#include "db/info.h"

#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sql/db_sql.h"

namespace sg3d::db {

DatabaseInfo ReadInfo(Database& db) {
  DatabaseInfo info;
  info.path = db.path();
  info.schema_version = db.SchemaVersion();
  Statement tables = db.Prepare(sql::kSelectTables);
  while (tables.Step()) {
    TableCount t;
    t.name = tables.Text(0);
    t.is_view = tables.Text(1) == "view";
    info.tables.push_back(t);
  }
  for (TableCount& t : info.tables) {
    // Identifiers cannot be bound; these come from sqlite_master and are quoted.
    std::string quoted = "\"";
    for (char c : t.name) quoted += (c == '"') ? std::string("\"\"") : std::string(1, c);
    quoted += "\"";
    Statement count = db.Prepare("SELECT count(*) FROM " + quoted);
    count.Step();
    t.rows = count.Int(0);
  }
  Statement runs =
      db.Prepare(info.schema_version >= 4 ? sql::kSelectStageRuns : sql::kSelectStageRunsV2);
  while (runs.Step()) {
    StageRun r;
    r.id = runs.Int(0);
    r.stage = runs.Text(1);
    r.parameters = runs.Text(2);
    r.software_version = runs.Text(3);
    r.started_at = runs.Text(4);
    r.finished_at = runs.Text(5);
    r.rows_written = runs.IsNull(6) ? 0 : runs.Int(6);
    r.message = runs.Text(7);
    r.cleared_by = runs.OptInt(8);
    info.stages.push_back(r);
  }
  return info;
}

std::string InfoToJson(const DatabaseInfo& info) {
  nlohmann::ordered_json j;
  j["path"] = info.path;
  j["schema_version"] = info.schema_version;
  j["tables"] = nlohmann::ordered_json::object();
  j["views"] = nlohmann::ordered_json::object();
  for (const auto& t : info.tables) j[t.is_view ? "views" : "tables"][t.name] = t.rows;
  j["stages"] = nlohmann::ordered_json::array();
  for (const auto& r : info.stages) {
    nlohmann::ordered_json s;
    s["id"] = r.id;
    s["stage"] = r.stage;
    s["parameters"] = nlohmann::json::parse(r.parameters, nullptr, false);
    s["software_version"] = r.software_version;
    s["started_at"] = r.started_at;
    s["finished_at"] = r.finished_at;
    s["rows_written"] = r.rows_written;
    s["message"] = r.message;
    s["cleared_by"] = r.cleared_by ? nlohmann::ordered_json(*r.cleared_by) : nullptr;
    j["stages"].push_back(s);
  }
  return j.dump(2);
}

std::string InfoToText(const DatabaseInfo& info) {
  std::ostringstream out;
  out << info.path << "  (schema version " << info.schema_version << ")\n\n";
  for (const auto& t : info.tables) {
    if (t.is_view) continue;
    out << "  " << std::left << std::setw(20) << t.name << std::right << std::setw(10) << t.rows
        << "\n";
  }
  out << "\nstages:\n";
  if (info.stages.empty()) out << "  (none)\n";
  for (const auto& r : info.stages) {
    out << "  " << std::setw(3) << r.id << "  " << std::left << std::setw(10) << r.stage
        << std::right << "  " << r.finished_at << "  v" << r.software_version << "  " << r.message;
    if (r.cleared_by) out << "  (cleared by run " << *r.cleared_by << ")";
    out << "\n";
  }
  return out.str();
}

}  // namespace sg3d::db
