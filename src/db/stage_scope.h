// The stage contract: one StageScope per stage run. It is the one place that opens the stage's
// transaction, marks the stage as writing (so the manual-change triggers of migration 2 ignore
// its writes), clears the outputs of the stage and of every later one, times the stage and
// writes its `stage_run` row at commit. A stage that throws is rolled back whole: the database
// is as it was before the stage.
//
//   db::StageScope scope(db, "rooms", clears);   // BEGIN IMMEDIATE, mark, start the clock
//   ... read what the stage needs, including its own earlier rows ...
//   scope.ClearOutputs();                         // this stage's and later stages' rows
//   ... write ...
//   scope.Commit(options.ToJson(), rows, "3 rooms");  // stage_run row, unmark, COMMIT
//
// For tests, SG3D_KILL_BEFORE_COMMIT=<stage> kills the process (SIGKILL) just before that
// stage's commit, with all its rows written: the database must come back as it was.
//
// The clear statements come from the caller (the pipeline's stage registry), in pipeline order
// starting with the stage itself: this library knows no stage above it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "db/database.h"

namespace sg3d::db {

class StageScope {
 public:
  // One stage's clear statement: the stage's name and the SQL that deletes what it wrote.
  struct Clear {
    std::string stage;
    std::string_view sql;
  };
  // `clears`: this stage's and each later stage's, in pipeline order; ClearOutputs runs them
  // latest first (later rows reference earlier ones), and Commit marks the stage_run rows of
  // those stages as cleared by this run.
  StageScope(Database& db, std::string stage, std::vector<Clear> clears);
  // Rolls back unless committed.
  ~StageScope();
  StageScope(const StageScope&) = delete;
  StageScope& operator=(const StageScope&) = delete;

  Database& db() const { return db_; }
  const std::string& stage() const { return stage_; }

  // Deletes what this stage and later stages wrote before. Call it exactly once, after reading
  // what the stage needs of its own earlier rows and before writing.
  void ClearOutputs();
  // Writes the stage_run row (stamped with the start and finish time and this build's version),
  // ends the writing mark and commits.
  void Commit(const std::string& parameters_json, int64_t rows_written, const std::string& message);

 private:
  Database& db_;
  std::string stage_;
  std::vector<Clear> clears_;
  std::string started_at_;
  Transaction txn_;
  bool cleared_ = false;
};

// Whether a run of `stage` is recorded whose outputs are still there (no later run cleared
// them): a stage that found nothing to do is told apart from one that never ran.
bool StageIsCurrent(Database& db, std::string_view stage);
// The options (JSON) that run was made with; nullopt when there is none.
std::optional<std::string> CurrentStageParameters(Database& db, std::string_view stage);

}  // namespace sg3d::db
