#include "db/stage_run.h"

#include "sg3d/version.h"
#include "sql/db_sql.h"
#include "util/error.h"
#include "util/time.h"

namespace sg3d::db {

void RecordStageRun(Database& db, const StageRecord& r) {
  db.Prepare(sql::kInsertStageRun)
      .Run(r.stage, r.parameters_json, std::string(sg3d::kVersion), r.started_at, UtcNowIso8601(),
           r.rows_written, r.message);
}

void ClearStageOutputs(Database& db, const std::string& stage) {
  // Later stages first: their rows reference the earlier ones.
  static const std::pair<const char*, std::string_view> kOrder[] = {
      {"frame", sql::kClearFrameOutputs},
      {"detect", sql::kClearDetectOutputs},
      {"aggregate", sql::kClearAggregateOutputs},
      {"project", sql::kClearProjectOutputs},
  };
  int first = -1;
  for (int i = 0; i < 4; ++i) {
    if (stage == kOrder[i].first) first = i;
  }
  SG3D_CHECK(first >= 0, "unknown stage ", stage);
  for (int i = 3; i >= first; --i) db.Exec(kOrder[i].second);
}

}  // namespace sg3d::db
