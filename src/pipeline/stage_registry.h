// The stage registry: the one list of pipeline stages. Each entry names a stage, checks and
// runs it, and hands db::StageScope the SQL that clears what it wrote (kept in the stage's own
// library). `sg3d build` (--from/--until, option checks before anything runs, progress lines,
// --help) and the clearing of later stages' outputs on a rerun are all driven by it.
//
// Adding a stage: write its library (options with Check() and ToJson(), a result, and
// `XResult RunX(db::StageScope&, const XOptions&)` that calls scope.ClearOutputs() before it
// writes and scope.Commit() at the end; a `clear_x_outputs` block in its .sql), give
// BuildOptions a member for its options, and add one entry in stage_registry.cc. Tests add
// stages of their own to a copy of the default registry.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "db/stage_scope.h"

namespace sg3d {

struct BuildOptions;

struct StageEntry {
  std::string name;     // as --from/--until and stage_run.stage spell it
  std::string summary;  // what it writes, one line (sg3d build --help)
  // Deletes the stage's outputs; run (latest stage first) when it or an earlier stage reruns.
  std::string_view clear_sql;
  // Throws for options this stage would refuse; runs before any stage of the build does.
  std::function<void(const BuildOptions&)> check;
  // Runs the stage inside `scope` and returns its progress line ("rooms: 9 rooms, ...").
  std::function<std::string(db::StageScope& scope, const BuildOptions&)> run;
};

class StageRegistry {
 public:
  // Appends a stage: stages run in the order they were added. Refuses a name used twice.
  void Add(StageEntry entry);
  const std::vector<StageEntry>& stages() const { return stages_; }
  // Index of `name`; throws naming `flag` and listing the stages if there is none.
  size_t Index(const std::string& name, std::string_view flag) const;
  // "ingest, frame, ..." for messages and --help.
  std::string Names() const;
  // A scope for stage `index`: it clears that stage's outputs and every later stage's.
  db::StageScope OpenScope(db::Database& db, size_t index) const;

 private:
  std::vector<StageEntry> stages_;
};

// ingest → frame → detect → aggregate → project → rooms → attributes → relations.
const StageRegistry& DefaultStages();

}  // namespace sg3d
