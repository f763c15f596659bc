// Query results as an aligned text table, for people (sg3d demo, sg3d sql).
#pragma once

#include <string>

#include "db/database.h"

namespace sg3d::db {

// Steps `statement` to the end (at most `max_rows` rows shown, the rest counted). Reals are
// printed with up to 3 decimals, NULL as NULL, blobs as their size.
std::string FormatTable(Statement& statement, size_t max_rows = 50);

// The statement's first row as "column: value" lines (NULL columns left out); empty if none.
std::string FormatRecord(Statement& statement);

// Every row as a JSON array of objects (reals as numbers, blobs as their size).
std::string FormatJson(Statement& statement);

}  // namespace sg3d::db
