// sg3d build: the pipeline's stages in order (DESIGN §5), each in its own transaction and
// recorded in stage_run, so that any part can be rerun on an existing database.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "aggregate/aggregate.h"
#include "attributes/attributes_stage.h"
#include "db/database.h"
#include "detect/detect_stage.h"
#include "framing/frame_stage.h"
#include "mvc/mvc.h"
#include "relations/relations_stage.h"
#include "rooms/rooms_stage.h"
#include "scan/ingest.h"

namespace sg3d {

// The stages this build knows, in pipeline order.
const std::vector<std::string>& PipelineStages();

struct BuildOptions {
  std::string scan_dir;         // needed when the ingest stage runs
  std::string from = "ingest";  // first stage to run
  std::string until;            // last stage to run; empty: the last one
  IngestOptions ingest;
  FrameOptions frame;
  DetectOptions detect;
  AggregateOptions aggregate;
  MvcOptions mvc;
  RoomsOptions rooms;
  AttributesOptions attributes;
  RelationsOptions relations;

  void Check() const;
};

// Runs the selected stages; `report` gets one line per finished stage.
void RunBuild(db::Database& db, const BuildOptions& options,
              const std::function<void(const std::string&)>& report);

}  // namespace sg3d
