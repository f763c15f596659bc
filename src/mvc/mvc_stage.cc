#include "mvc/mvc_stage.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>

#include "db/bulk_insert.h"
#include "db/edit.h"
#include "db/merge.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "mvc/split.h"
#include "sql/mvc_sql.h"
#include "util/error.h"
#include "util/majority.h"

namespace sg3d {

ProjectResult RunProject(db::StageScope& scope, const ProjectOptions& options) {
  options.Check();
  db::Database& db = scope.db();
  const Mesh mesh = db::ReadMesh(db);
  std::vector<MvcPanorama> panos;
  std::vector<int64_t> camera_ids;
  size_t instances = 0;
  {
    db::InstanceReader reader(db);
    for (const db::PanoramaRow& row : db::ReadPanoramas(db)) {
      MvcPanorama p;
      p.width = row.width;
      p.height = row.height;
      p.world_from_camera = row.world_from_camera;
      for (db::InstanceRow& i : reader.Of(row, "aggregate")) {
        p.instances.push_back({std::move(i.cls), i.score.value_or(0.0), std::move(i.mask)});
      }
      instances += p.instances.size();
      camera_ids.push_back(row.id);
      panos.push_back(std::move(p));
    }
    if (panos.empty()) Fail(db.path(), ": no panoramas (run ingest first)");
    if (instances == 0 && !db::StageIsCurrent(db, "aggregate")) {
      Fail(db.path(), ": no panorama instances to project (run aggregate first)");
    }
  }
  // Nothing detected (the aggregate stage ran and found no instance): zero objects, so that the
  // rooms and later stages still run.
  Progress progress("project", "panorama passes", panos.size() * MvcPasses(options.mvc));
  const MvcResult r =
      instances == 0 ? MvcResult{} : MultiViewConsistency(mesh, panos, options.mvc, &progress);

  ProjectResult result;
  result.panoramas = panos.size();
  int64_t next_id = db::FirstUnusedId(db, "object");  // before the old objects go
  scope.ClearOutputs();  // the old objects' verdicts and classes wait in carried_edit
  // People's merges, splits, verdicts and relabels (sg3d serve, sg3d set, sg3d merge, sg3d split)
  // on the objects of an earlier run go to the new object that is the same thing: more than half
  // of each one's faces are the other's. Merges and splits go first, in the order people made
  // them, so that a verdict on a merged or split-off object finds the new one.
  std::vector<int32_t> face_new(mesh.NumFaces(), -1);
  for (size_t k = 0; k < r.objects.size(); ++k) {
    for (uint32_t f : r.objects[k].faces) face_new[f] = static_cast<int32_t>(k);
  }
  const std::vector<db::MergeRecord> merges = db::ReadMerges(db, "object");
  const std::vector<db::SplitRecord> splits = db::ReadSplits(db);
  const int32_t made = static_cast<int32_t>(r.objects.size());  // split pieces are numbered on
  const std::vector<db::Replay> replays = db::MatchReplays(merges, splits, &face_new, made);
  const std::vector<db::CarriedEdit> edits = db::TakeCarriedEdits(db, "object");
  SameThings same(face_new);
  for (size_t e = 0; e < edits.size(); ++e) {
    for (int64_t f : edits[e].faces) same.Add(static_cast<int64_t>(e), f);
  }
  std::vector<std::string> cls(r.objects.size());
  std::map<int32_t, const db::CarriedEdit*> carried;  // by new object (or split piece)
  for (size_t k = 0; k < r.objects.size(); ++k) cls[k] = r.objects[k].cls;
  for (const auto& [e, k] : same.Matches()) {
    carried[k] = &edits[e];
    if (k < made && edits[e].cls) cls[k] = *edits[e].cls;
  }
  db::Statement b = db.Prepare(sql::kProjectBuilding);
  if (!b.Step()) Fail(db.path(), ": no building (run ingest first)");
  const int64_t building = b.Int(0);
  db::Statement insert_object = db.Prepare(sql::kInsertProjectObject);
  db::BulkInsert upsert_face(db, sql::kUpsertFaceObjects, 2, sql::kUpsertFaceObjectsTail);
  std::vector<int64_t> object_ids;
  db::Statement carry = db.Prepare(sql::kProjectCarryReview);
  db::Statement record_class = db.Prepare(sql::kProjectRecordCarriedClass);
  for (size_t k = 0; k < r.objects.size(); ++k) {
    const MvcObject& o = r.objects[k];
    const Mesh::Extent e = mesh.FaceSetExtent(o.faces);
    const Eigen::Vector3d c = e.box.center(), s = e.box.sizes();
    insert_object.Run(building, cls[k], o.score, c.x(), c.y(), c.z(), s.x(), s.y(), s.z(), e.area,
                      static_cast<int64_t>(o.views), next_id++);
    object_ids.push_back(db.LastInsertRowId());
    if (carried.count(static_cast<int32_t>(k))) {
      const db::CarriedEdit* e = carried[static_cast<int32_t>(k)];
      carry.Run(object_ids.back(), e->review, e->verified_at);
      if (e->cls)
        record_class.Run(object_ids.back(), o.cls, *e->cls, e->changed_by + " (carried over)");
      ++result.carried;
    }
    for (uint32_t f : o.faces) upsert_face.Add(static_cast<int64_t>(f), object_ids.back());
    result.faces += o.faces.size();
  }
  upsert_face.Flush();
  db::Statement insert_candidate = db.Prepare(sql::kInsertObjectCandidate);
  for (const MvcObject& o : r.rejected) {
    const Mesh::Extent e = mesh.FaceSetExtent(o.faces);
    const Eigen::Vector3d c = e.box.center(), s = e.box.sizes();
    insert_candidate.Run(building, o.cls, o.score, static_cast<int64_t>(o.views),
                         static_cast<int64_t>(o.faces.size()), e.area, c.x(), c.y(), c.z(), s.x(),
                         s.y(), s.z(), o.rejected);
  }
  db::Statement insert_pose = db.Prepare(sql::kInsertRefinedPose);
  for (size_t p = 0; p < r.poses.size(); ++p) {
    const MvcPose& q = r.poses[p];
    const Eigen::Quaterniond& rot = q.refined.rotation;
    insert_pose.Run(camera_ids[p], q.refined.position.x(), q.refined.position.y(),
                    q.refined.position.z(), rot.w(), rot.x(), rot.y(), rot.z(), q.rotation_deg,
                    q.translation_m, q.agreement_before, q.agreement_after,
                    static_cast<int64_t>(q.samples));
  }
  db::Statement insert_instance = db.Prepare(sql::kInsertProjectInstance);
  for (size_t p = 0; p < r.projected.size(); ++p) {
    for (const auto& [obj, rle] : r.projected[p]) {
      int x, y, w, h;
      rle.BoundingBox(&x, &y, &w, &h);
      insert_instance.Run(camera_ids[p], cls[obj], r.objects[obj].score,
                          static_cast<int64_t>(rle.Area()), x, y, w, h, RleToString(rle),
                          object_ids[obj]);
      ++result.instances;
    }
  }
  std::unique_ptr<RaycastScene> scene;  // built only for a split to make again
  const db::Carried again = db::CarryReplays(
      db, "object", merges, splits, replays, &object_ids,
      [&](int64_t node, const std::vector<int64_t>& faces, const db::SplitRecord& record) {
        if (!scene) scene = std::make_unique<RaycastScene>(mesh);
        return ApplySplit(db, mesh, *scene,
                          {node, faces, record.cls, record.changed_by + " (carried over)"})
            .second;
      });
  for (const auto& [k, e] : carried) {  // the verdicts and classes of split-off pieces
    if (k < made) continue;
    carry.Run(object_ids.at(k), e->review, e->verified_at);
    if (e->cls) {
      const db::Replay& p = *std::find_if(replays.begin(), replays.end(), [k = k](const auto& p) {
        return p.split && p.other == k;
      });
      db.RunScript(sql::kProjectCarryClass, object_ids.at(k), *e->cls);
      record_class.Run(object_ids.at(k), splits.at(p.record).cls, *e->cls,
                       e->changed_by + " (carried over)");
    }
    ++result.carried;
  }
  result.merges = again.merges;
  result.splits = again.splits;
  result.objects = r.objects.size() - result.merges + result.splits;
  if (result.merges || result.splits) {  // instances united or split
    db::Statement n = db.Prepare(sql::kProjectInstanceCount);
    if (n.Step()) result.instances = n.Int(0);
  }
  result.rejected = r.rejected.size();
  result.refined_poses = r.poses.size();
  std::string poses;
  if (!r.poses.empty()) {
    std::vector<double> deg;
    for (const MvcPose& q : r.poses) deg.push_back(q.rotation_deg);
    std::nth_element(deg.begin(), deg.begin() + deg.size() / 2, deg.end());
    char buf[96];
    std::snprintf(buf, sizeof buf, "; %zu poses refined (median correction %.2f deg)",
                  r.poses.size(), deg[deg.size() / 2]);
    poses = buf;
  }
  scope.Commit(
      options.ToJson(),
      static_cast<int64_t>(result.objects + result.instances + result.rejected +
                           result.refined_poses),
      std::to_string(result.objects) + " objects (" + options.mvc.mode +
          " multi-view consistency) over " + std::to_string(result.faces) + " faces, " +
          std::to_string(result.rejected) + " pieces kept out (object_candidate), " +
          std::to_string(result.instances) + " back-projected panorama instances" + poses +
          (result.carried ? "; " + std::to_string(result.carried) +
                                " people's verdicts or classes carried over"
                          : "") +
          (result.merges ? "; " + std::to_string(result.merges) + " people's merges made again"
                         : "") +
          (result.splits ? "; " + std::to_string(result.splits) + " people's splits made again"
                         : ""));
  return result;
}

}  // namespace sg3d
