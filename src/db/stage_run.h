// stage_run rows: which stage ran, with which options and software version, when.
#pragma once

#include <cstdint>
#include <string>

#include "db/database.h"

namespace sg3d::db {

struct StageRecord {
  std::string stage;            // ingest, frame, detect, ...
  std::string parameters_json;  // the stage's options as a JSON object
  std::string started_at;       // UTC ISO 8601 (UtcNowIso8601 when the stage began)
  int64_t rows_written = 0;
  std::string message;
};

// Writes the row, stamped with the finishing time and this build's version. Call it inside the
// stage's transaction, so that a failed stage leaves no row.
void RecordStageRun(Database& db, const StageRecord& record);

// Deletes the rows that `stage` writes and everything later stages made from them (frame →
// detect → aggregate → project → rooms → attributes → relations), so that a rerun leaves nothing
// stale. Call it inside the stage's transaction, before writing.
void ClearStageOutputs(Database& db, const std::string& stage);

// While alive, the stage's writes to columns people may also set (a room's category, the
// building's function) are the stage's: the manual-change triggers of migration 2 ignore them.
// Create it inside the stage's transaction.
class StageWriting {
 public:
  StageWriting(Database& db, std::string stage);
  ~StageWriting();
  StageWriting(const StageWriting&) = delete;
  StageWriting& operator=(const StageWriting&) = delete;

 private:
  Database& db_;
  std::string stage_;
};

}  // namespace sg3d::db
