#include "mvc/mvc_stage.h"

#include "db/bulk_insert.h"
#include "db/mesh_store.h"
#include "db/pose_columns.h"
#include "db/stage_run.h"
#include "sql/mvc_sql.h"
#include "util/error.h"
#include "util/time.h"

namespace sg3d {

ProjectResult RunProject(db::Database& db, const MvcOptions& options) {
  options.Check();
  const std::string started = UtcNowIso8601();
  const Mesh mesh = db::ReadMesh(db);
  std::vector<MvcPanorama> panos;
  std::vector<int64_t> camera_ids;
  {
    db::Statement cams = db.Prepare(sql::kProjectPanoramas);
    db::Statement inst = db.Prepare(sql::kProjectInstances);
    size_t instances = 0;
    while (cams.Step()) {
      MvcPanorama p;
      p.width = static_cast<int>(cams.Int(1));
      p.height = static_cast<int>(cams.Int(2));
      p.world_from_camera = db::PoseColumns(cams, 3);
      inst.BindAll(cams.Int(0), std::string("aggregate"));
      while (inst.Step()) {
        p.instances.push_back({inst.Text(0), inst.OptDouble(1).value_or(0.0),
                               RleFromString(inst.Text(2), p.height, p.width)});
      }
      instances += p.instances.size();
      camera_ids.push_back(cams.Int(0));
      panos.push_back(std::move(p));
    }
    if (panos.empty()) Fail(db.path(), ": no panoramas (run ingest first)");
    if (instances == 0) Fail(db.path(), ": no panorama instances to project (run aggregate first)");
  }
  const MvcResult r = MultiViewConsistency(mesh, panos, options);

  ProjectResult result;
  result.panoramas = panos.size();
  db::Transaction txn(db);
  db::ClearStageOutputs(db, "project");
  db::Statement b = db.Prepare(sql::kProjectBuilding);
  if (!b.Step()) Fail(db.path(), ": no building (run ingest first)");
  const int64_t building = b.Int(0);
  db::Statement insert_object = db.Prepare(sql::kInsertProjectObject);
  db::BulkInsert upsert_face(db, sql::kUpsertFaceObjects, 2, sql::kUpsertFaceObjectsTail);
  std::vector<int64_t> object_ids;
  for (const MvcObject& o : r.objects) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    double surface = 0;
    for (uint32_t f : o.faces) {
      for (int k = 0; k < 3; ++k) {
        lo = lo.cwiseMin(mesh.FaceVertex(f, k));
        hi = hi.cwiseMax(mesh.FaceVertex(f, k));
      }
      surface += mesh.FaceArea(f);
    }
    const Eigen::Vector3d c = 0.5 * (lo + hi), s = hi - lo;
    insert_object.Run(building, o.cls, o.score, c.x(), c.y(), c.z(), s.x(), s.y(), s.z(), surface);
    object_ids.push_back(db.LastInsertRowId());
    for (uint32_t f : o.faces) upsert_face.Add(static_cast<int64_t>(f), object_ids.back());
    result.faces += o.faces.size();
  }
  upsert_face.Flush();
  db::Statement insert_instance = db.Prepare(sql::kInsertProjectInstance);
  for (size_t p = 0; p < panos.size(); ++p) {
    for (const auto& [obj, rle] : r.projected[p]) {
      int x, y, w, h;
      rle.BoundingBox(&x, &y, &w, &h);
      insert_instance.Run(camera_ids[p], r.objects[obj].cls, r.objects[obj].score,
                          static_cast<int64_t>(rle.Area()), x, y, w, h, RleToString(rle),
                          object_ids[obj]);
      ++result.instances;
    }
  }
  result.objects = r.objects.size();
  db::RecordStageRun(
      db, {"project", options.ToJson(), started,
           static_cast<int64_t>(result.objects + result.instances),
           std::to_string(result.objects) + " objects (" + options.mode +
               " multi-view consistency) over " + std::to_string(result.faces) + " faces, " +
               std::to_string(result.instances) + " back-projected panorama instances"});
  txn.Commit();
  return result;
}

}  // namespace sg3d
