// The numbered migrations of migrations/, embedded at build time, in order.
#pragma once

#include <string_view>
#include <vector>

namespace sg3d::db {

struct Migration {
  int version;            // the schema version after applying it
  std::string_view name;  // file name without the number
  std::string_view sql;
};

const std::vector<Migration>& Migrations();
// The current full schema (schema/schema.sql); equal to applying every migration.
std::string_view CurrentSchemaSql();
const char* SoftwareVersion();

}  // namespace sg3d::db
