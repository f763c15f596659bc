#include "pipeline/build.h"

#include <algorithm>

#include "aggregate/aggregate_stage.h"
#include "mvc/mvc_stage.h"
#include "util/error.h"

namespace sg3d {

const std::vector<std::string>& PipelineStages() {
  static const std::vector<std::string> stages = {"ingest",  "frame", "detect",     "aggregate",
                                                  "project", "rooms", "attributes", "relations"};
  return stages;
}

namespace {

int StageIndex(const std::string& name, const char* flag) {
  const auto& s = PipelineStages();
  auto it = std::find(s.begin(), s.end(), name);
  if (it == s.end()) {
    std::string list;
    for (const auto& n : s) list += (list.empty() ? "" : ", ") + n;
    Fail(flag, ": unknown stage '", name, "' (stages: ", list, ")");
  }
  return static_cast<int>(it - s.begin());
}

}  // namespace

void BuildOptions::Check() const {
  const int a = StageIndex(from, "--from");
  const int b =
      until.empty() ? static_cast<int>(PipelineStages().size()) - 1 : StageIndex(until, "--until");
  if (a > b) Fail("--from ", from, " comes after --until ", until);
  if (a == 0 && scan_dir.empty()) Fail("build: the ingest stage needs a scan folder");
  // Options of the stages that will run, before any of them does.
  auto runs = [&](const char* stage) {
    const int i = StageIndex(stage, "stage");
    return a <= i && i <= b;
  };
  if (runs("ingest")) ingest.Check();
  if (runs("frame")) frame.Check();
  if (runs("detect")) detect.Check();
  if (runs("aggregate")) aggregate.Check();
  if (runs("project")) mvc.Check();
  if (runs("rooms")) rooms.Check();
  if (runs("attributes")) attributes.Check();
}

void RunBuild(db::Database& db, const BuildOptions& o,
              const std::function<void(const std::string&)>& report) {
  o.Check();
  const int a = StageIndex(o.from, "--from");
  const int b = o.until.empty() ? static_cast<int>(PipelineStages().size()) - 1
                                : StageIndex(o.until, "--until");
  for (int i = a; i <= b; ++i) {
    const std::string& stage = PipelineStages()[i];
    if (stage == "ingest") {
      const IngestResult r = Ingest(o.scan_dir, db, o.ingest);
      report("ingest: " + std::to_string(r.panoramas) + " panoramas, " + std::to_string(r.faces) +
             " faces");
    } else if (stage == "frame") {
      const FrameResult r = RunFrame(db, o.frame);
      report("frame: " + std::to_string(r.frames) + " frames (" + o.frame.frame_set + ")");
    } else if (stage == "detect") {
      const DetectResult r = RunDetect(db, o.detect);
      report("detect: " + std::to_string(r.detections) + " detections (" + o.detect.detector +
             (o.detect.detector == "oracle" ? ", simulated" : "") + "), " +
             std::to_string(r.below_threshold) + " below the score threshold");
    } else if (stage == "aggregate") {
      const AggregateStageResult r = RunAggregate(db, o.aggregate);
      report("aggregate: " + std::to_string(r.instances) + " panorama instances");
    } else if (stage == "project") {
      const ProjectResult r = RunProject(db, o.mvc);
      report("project: " + std::to_string(r.objects) + " objects (" + o.mvc.mode +
             " multi-view consistency), " + std::to_string(r.instances) +
             " back-projected panorama instances");
    } else if (stage == "rooms") {
      const RoomsResult r = RunRooms(db, o.rooms);
      report("rooms: " + std::to_string(r.floors) + " floors, " + std::to_string(r.rooms) +
             " rooms (" + (r.given ? "given with the scan" : "segmented") + "), " +
             std::to_string(r.objects_placed) + " objects and " + std::to_string(r.cameras_placed) +
             " cameras placed");
    } else if (stage == "attributes") {
      const AttributesResult r = RunAttributes(db, o.attributes);
      report("attributes: " + std::to_string(r.objects) + " objects, " + std::to_string(r.rooms) +
             " rooms, " + std::to_string(r.voxels) + " voxels");
    } else if (stage == "relations") {
      const RelationsResult r = RunRelations(db, o.relations);
      report("relations: " + std::to_string(r.object_pairs) + " object pairs, " +
             std::to_string(r.room_pairs) + " room pairs");
    }
  }
}

}  // namespace sg3d
