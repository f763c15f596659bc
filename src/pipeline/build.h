// sg3d build: the registry's stages in order, each in its own transaction (db::StageScope) and
// recorded in stage_run, so that any part can be rerun on an existing database.
#pragma once

#include <functional>
#include <string>

#include "aggregate/aggregate_stage.h"
#include "attributes/attributes_stage.h"
#include "db/database.h"
#include "detect/detect_stage.h"
#include "framing/frame_stage.h"
#include "mvc/mvc_stage.h"
#include "pipeline/stage_registry.h"
#include "relations/relations_stage.h"
#include "rooms/rooms_stage.h"
#include "datasets/ingest.h"

namespace sg3d {

// The options of every stage of the default registry, and which stages to run.
struct BuildOptions {
  std::string from;   // first stage to run; empty: the first one
  std::string until;  // last stage to run; empty: the last one
  IngestOptions ingest;
  FrameOptions frame;
  DetectOptions detect;
  AggregateOptions aggregate;
  ProjectOptions project;
  RoomsOptions rooms;
  AttributesOptions attributes;
  RelationsOptions relations;

  // Checks --from/--until against `stages` and the options of every stage that will run.
  void Check(const StageRegistry& stages = DefaultStages()) const;
};

// The stages --from .. --until of `stages`, as indices (first, last).
std::pair<size_t, size_t> SelectedStages(const BuildOptions& options,
                                         const StageRegistry& stages = DefaultStages());

// Checks everything first, then runs the selected stages; `report` gets one line per finished
// stage. A failing stage is rolled back whole; the stages before it stay committed.
void RunBuild(db::Database& db, const BuildOptions& options,
              const std::function<void(const std::string&)>& report,
              const StageRegistry& stages = DefaultStages());

// Runs one stage of the default registry by hand, with the options of `options` (tests,
// benchmarks): the same scope, clearing and stage_run row as in a build.
template <typename Result, typename Options>
Result RunStage(db::Database& db, const std::string& name,
                Result (*run)(db::StageScope&, const Options&), const Options& options) {
  const StageRegistry& stages = DefaultStages();
  db::StageScope scope = stages.OpenScope(db, stages.Index(name, "stage"));
  return run(scope, options);
}

}  // namespace sg3d
