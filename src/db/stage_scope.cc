#include "db/stage_scope.h"

#include <csignal>
#include <cstdlib>

#include "db/migrations.h"
#include "sql/db_sql.h"
#include "util/error.h"
#include "util/time.h"

namespace sg3d::db {

StageScope::StageScope(Database& db, std::string stage, std::vector<Clear> clears)
    : db_(db),
      stage_(std::move(stage)),
      clears_(std::move(clears)),
      started_at_(UtcNowIso8601()),
      txn_(db) {
  db_.Prepare(sql::kBeginStageWriting).Run(stage_);
}

StageScope::~StageScope() = default;  // txn_ rolls back, the mark with it

void StageScope::ClearOutputs() {
  SG3D_CHECK(!cleared_, stage_, ": outputs cleared twice");
  for (auto it = clears_.rbegin(); it != clears_.rend(); ++it) db_.Exec(it->sql);
  cleared_ = true;
}

void StageScope::Commit(const std::string& parameters_json, int64_t rows_written,
                        const std::string& message) {
  SG3D_CHECK(cleared_, stage_, ": committed without clearing its earlier outputs");
  db_.Prepare(sql::kInsertStageRun)
      .Run(stage_, parameters_json, std::string(SoftwareVersion()), started_at_, UtcNowIso8601(),
           rows_written, message);
  const int64_t run = db_.LastInsertRowId();
  Statement mark = db_.Prepare(sql::kMarkStageRunsCleared);
  for (const Clear& c : clears_) mark.Run(run, c.stage);
  db_.Prepare(sql::kEndStageWriting).Run(stage_);
  // Fault injection for the crash-safety tests: SG3D_KILL_BEFORE_COMMIT=<stage> kills the
  // process with every row of that stage written and nothing committed.
  if (const char* kill = std::getenv("SG3D_KILL_BEFORE_COMMIT"); kill && stage_ == kill) {
    std::raise(SIGKILL);
  }
  txn_.Commit();
}

bool StageIsCurrent(Database& db, std::string_view stage) {
  Statement s = db.Prepare(sql::kStageIsCurrent);
  s.BindAll(stage);
  return s.Step();
}

std::optional<std::string> CurrentStageParameters(Database& db, std::string_view stage) {
  Statement s = db.Prepare(sql::kCurrentStageParameters);
  s.BindAll(stage);
  if (!s.Step()) return std::nullopt;
  return s.Text(0);
}

}  // namespace sg3d::db
