// What a database holds: row counts per table, schema version, stage history (sg3d info).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"

namespace sg3d::db {

struct TableCount {
  std::string name;
  bool is_view = false;
  int64_t rows = 0;
};

struct StageRun {
  int64_t id = 0;
  std::string stage, parameters, software_version, started_at, finished_at, message;
  int64_t rows_written = 0;
  std::optional<int64_t> cleared_by;  // the later run that cleared this one's rows
};

struct DatabaseInfo {
  std::string path;
  int schema_version = 0;
  std::vector<TableCount> tables;  // tables first, then views, by name
  std::vector<StageRun> stages;    // in the order they ran
};

DatabaseInfo ReadInfo(Database& db);
std::string InfoToJson(const DatabaseInfo& info);
std::string InfoToText(const DatabaseInfo& info);

}  // namespace sg3d::db
