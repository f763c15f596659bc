#include "db/stage_run.h"

#include <iterator>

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
      {"frame", sql::kClearFrameOutputs},         {"detect", sql::kClearDetectOutputs},
      {"aggregate", sql::kClearAggregateOutputs}, {"project", sql::kClearProjectOutputs},
      {"rooms", sql::kClearRoomsOutputs},         {"attributes", sql::kClearAttributesOutputs},
      {"relations", sql::kClearRelationsOutputs},
  };
  constexpr int kStages = static_cast<int>(std::size(kOrder));
  int first = -1;
  for (int i = 0; i < kStages; ++i) {
    if (stage == kOrder[i].first) first = i;
  }
  SG3D_CHECK(first >= 0, "unknown stage ", stage);
  for (int i = kStages - 1; i >= first; --i) db.Exec(kOrder[i].second);
}

StageWriting::StageWriting(Database& db, std::string stage) : db_(db), stage_(std::move(stage)) {
  db_.Prepare(sql::kBeginStageWriting).Run(stage_);
}

StageWriting::~StageWriting() {
  try {
    db_.Prepare(sql::kEndStageWriting).Run(stage_);
  } catch (...) {  // the transaction is being rolled back: nothing to undo
  }
}

}  // namespace sg3d::db
