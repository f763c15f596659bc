#include "db/stage_run.h"

#include "sg3d/version.h"
#include "sql/db_sql.h"
#include "util/time.h"

namespace sg3d::db {

void RecordStageRun(Database& db, const StageRecord& r) {
  db.Prepare(sql::kInsertStageRun)
      .Run(r.stage, r.parameters_json, std::string(sg3d::kVersion), r.started_at, UtcNowIso8601(),
           r.rows_written, r.message);
}

}  // namespace sg3d::db
