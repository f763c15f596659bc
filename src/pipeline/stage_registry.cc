#include "pipeline/stage_registry.h"

#include <cstdio>

#include "pipeline/build.h"
#include "sql/aggregate_sql.h"
#include "sql/attributes_sql.h"
#include "sql/datasets_sql.h"
#include "sql/detect_sql.h"
#include "sql/frame_stage_sql.h"
#include "sql/mvc_sql.h"
#include "sql/relations_sql.h"
#include "sql/rooms_sql.h"
#include "util/error.h"

namespace sg3d {

void StageRegistry::Add(StageEntry entry) {
  for (const StageEntry& s : stages_) {
    SG3D_CHECK(s.name != entry.name, "stage '", entry.name, "' registered twice");
  }
  SG3D_CHECK(entry.check && entry.run, "stage '", entry.name, "' needs check and run");
  stages_.push_back(std::move(entry));
}

size_t StageRegistry::Index(const std::string& name, std::string_view flag) const {
  for (size_t i = 0; i < stages_.size(); ++i) {
    if (stages_[i].name == name) return i;
  }
  Fail(flag, ": unknown stage '", name, "' (stages: ", Names(), ")");
}

std::string StageRegistry::Names() const {
  std::string list;
  for (const StageEntry& s : stages_) list += (list.empty() ? "" : ", ") + s.name;
  return list;
}

db::StageScope StageRegistry::OpenScope(db::Database& db, size_t index) const {
  SG3D_CHECK(index < stages_.size(), "no stage ", index);
  std::vector<db::StageScope::Clear> clears;
  for (size_t i = index; i < stages_.size(); ++i) {
    clears.push_back({stages_[i].name, stages_[i].clear_sql});
  }
  return db::StageScope(db, stages_[index].name, std::move(clears));
}

namespace {

std::string N(size_t n) { return std::to_string(n); }

// An entry whose options are the BuildOptions member `member`.
template <typename Options, typename Result>
StageEntry Entry(std::string name, std::string summary, std::string_view clear_sql,
                 Options BuildOptions::*member, Result (*run)(db::StageScope&, const Options&),
                 std::string (*line)(const Result&, const Options&)) {
  StageEntry e;
  e.name = std::move(name);
  e.summary = std::move(summary);
  e.clear_sql = clear_sql;
  e.check = [member](const BuildOptions& o) { (o.*member).Check(); };
  e.run = [member, run, line](db::StageScope& scope, const BuildOptions& o) {
    const Options& options = o.*member;
    return scope.stage() + ": " + line(run(scope, options), options);
  };
  return e;
}

StageRegistry MakeDefaultStages() {
  StageRegistry r;
  r.Add(Entry(
      "ingest", "scan folder → building, cameras, mesh (and the scan's rooms)",
      sql::kClearIngestOutputs, &BuildOptions::ingest, &RunIngest,
      +[](const IngestResult& r, const IngestOptions&) {
        return N(r.panoramas) + " panoramas, " + (r.images ? N(r.images) + " images, " : "") +
               N(r.faces) + " faces";
      }));
  r.Add(Entry(
      "frame", "frame rows: the frame set of every panorama, the frames of every image",
      sql::kClearFrameOutputs, &BuildOptions::frame, &RunFrame,
      +[](const FrameResult& r, const FrameOptions& o) {
        return N(r.frames) + " frames (" + (r.panoramas ? o.frame_set : "") +
               (r.panoramas && r.pinholes ? ", " : "") +
               (r.pinholes ? N(r.images) + " of " + N(r.pinholes) + " images " + o.image_frames +
                                 "; " + ImageChoiceText(o, r.image_stride)
                           : "") +
               ")";
      }));
  r.Add(Entry(
      "detect", "detection rows: a detector on every frame", sql::kClearDetectOutputs,
      &BuildOptions::detect, &RunDetect, +[](const DetectResult& r, const DetectOptions& o) {
        char threshold[32];
        std::snprintf(threshold, sizeof threshold, "%.2f", o.Threshold());
        return N(r.detections) + " detections (" + o.detector +
               (o.detector == "oracle" ? ", simulated" : "") + "), " + N(r.below_threshold) +
               " below the score threshold " + threshold +
               (o.score_threshold ? "" : " (the detector's default)");
      }));
  r.Add(Entry(
      "aggregate", "pano_instance rows: the frames' detections voted onto each panorama",
      sql::kClearAggregateOutputs, &BuildOptions::aggregate, &RunAggregate,
      +[](const AggregateResult& r, const AggregateOptions&) {
        return N(r.instances) + " panorama instances";
      }));
  r.Add(Entry(
      "project", "objects on the mesh (multi-view consistency), back-projected instances",
      sql::kClearProjectOutputs, &BuildOptions::project, &RunProject,
      +[](const ProjectResult& r, const ProjectOptions& o) {
        return N(r.objects) + " objects (" + o.mvc.mode + " multi-view consistency), " +
               N(r.instances) + " back-projected panorama instances" +
               (r.carried ? ", " + N(r.carried) + " people's verdicts or classes carried over"
                          : "") +
               (r.merges ? ", " + N(r.merges) + " people's merges made again" : "") +
               (r.splits ? ", " + N(r.splits) + " people's splits made again" : "") +
               (r.masks ? ", " + N(r.masks) + " people's drawn masks made again" : "");
      }));
  r.Add(Entry(
      "rooms", "floors, rooms, parent rooms of objects and cameras, scene categories",
      sql::kClearRoomsOutputs, &BuildOptions::rooms, &RunRooms,
      +[](const RoomsResult& r, const RoomsOptions&) {
        return N(r.floors) + " floors, " + N(r.rooms) + " rooms (" +
               (r.given ? "given with the scan" : "segmented") + "), " + N(r.objects_placed) +
               " objects and " + N(r.cameras_placed) + " cameras placed" +
               (r.merges ? ", " + N(r.merges) + " people's merges made again" : "");
      }));
  r.Add(Entry(
      "attributes", "object, room and building measures; voxel occupancy",
      sql::kClearAttributesOutputs, &BuildOptions::attributes, &RunAttributes,
      +[](const AttributesResult& r, const AttributesOptions&) {
        return N(r.objects) + " objects, " + N(r.rooms) + " rooms, " + N(r.voxels) + " voxels";
      }));
  r.Add(Entry(
      "relations", "object_pair and room_pair: the camera-independent relationships",
      sql::kClearRelationsOutputs, &BuildOptions::relations, &RunRelations,
      +[](const RelationsResult& r, const RelationsOptions&) {
        return N(r.object_pairs) + " object pairs, " + N(r.room_pairs) + " room pairs";
      }));
  return r;
}

}  // namespace

const StageRegistry& DefaultStages() {
  static const StageRegistry stages = MakeDefaultStages();
  return stages;
}

}  // namespace sg3d
