#include "mvc/mvc_stage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "db/bulk_insert.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "edits/carry.h"
#include "edits/edit.h"
#include "edits/reshape.h"
#include "framing/depth_image.h"
#include "sql/mvc_sql.h"
#include "util/error.h"

namespace sg3d {

namespace {

// The panoramas with their registered poses and the aggregate stage's instances.
struct ProjectInputs {
  std::vector<MvcPanorama> panoramas;
  std::vector<int64_t> camera_ids;  // per panorama
  size_t instances = 0;
};

// A posed RGB-D frame's depth as points in its camera frame (m): every k-th pixel each way, k
// so that about 20 000 are kept (4 800 of a 640 × 480 depth image at k = 4 would do; more cost
// little against a cast of the image). Values over 10 m are the sensor's far noise.
std::vector<Eigen::Vector3f> DepthPoints(const std::string& path, const PinholeModel& lens) {
  const DepthImage d = ReadDepthImage(path, lens);
  std::vector<Eigen::Vector3f> out;
  if (!d.lens) return out;
  const int k =
      std::max(1, static_cast<int>(std::sqrt(d.width * static_cast<double>(d.height) / 20000.0)));
  for (int y = k / 2; y < d.height; y += k) {
    for (int x = k / 2; x < d.width; x += k) {
      const uint16_t mm = d.mm[static_cast<size_t>(y) * d.width + x];
      if (mm == 0 || mm > 10000) continue;
      const Eigen::Vector3d ray = d.lens->PixelToRay(x + 0.5, y + 0.5);
      out.push_back((ray * (mm / 1000.0 / ray.z())).cast<float>());
    }
  }
  return out;
}

ProjectInputs ReadProjectInputs(db::Database& db, bool with_depth) {
  ProjectInputs in;
  db::InstanceReader reader(db);
  db::Statement frames_of = db.Prepare(sql::kInstanceFrames);
  db::Statement framed = db.Prepare(sql::kCameraFrameCount);
  const std::vector<db::PanoramaRow> cameras = db::ReadCameraImages(db);
  const std::vector<std::string> depth = DepthImagePaths(db, cameras);
  for (size_t k = 0; k < cameras.size(); ++k) {
    const db::PanoramaRow& row = cameras[k];
    framed.BindAll(row.id);
    framed.Step();
    const bool has_frames = framed.Int(0) > 0;
    MvcPanorama p;
    p.width = row.width;
    p.height = row.height;
    p.pinhole = row.pinhole;
    p.world_from_camera = row.world_from_camera;
    std::map<int64_t, int> frames;
    frames_of.BindAll(row.id);
    while (frames_of.Step()) frames[frames_of.Int(0)] = static_cast<int>(frames_of.Int(1));
    for (db::InstanceRow& i : reader.Of(row, "aggregate")) {
      // An instance without detections (written by hand or another tool) counts as one frame.
      const auto f = frames.find(i.id);
      p.instances.push_back({std::move(i.cls), i.score.value_or(0.0), std::move(i.mask),
                             f == frames.end() ? 1 : f->second});
    }
    // A camera the frame stage left out (--image-stride), with no instances of its own, was
    // not looked at: it must not vote background on what it sees.
    if (!has_frames && p.instances.empty()) continue;
    if (with_depth && row.pinhole && !depth[k].empty()) {
      p.depth_points = DepthPoints(depth[k], *row.pinhole);
    }
    in.instances += p.instances.size();
    in.camera_ids.push_back(row.id);
    in.panoramas.push_back(std::move(p));
  }
  if (in.panoramas.empty()) Fail(db.path(), ": no panoramas or images (run ingest first)");
  if (in.instances == 0 && !db::StageIsCurrent(db, "aggregate")) {
    Fail(db.path(), ": no panorama instances to project (run aggregate first)");
  }
  return in;
}

// The pieces kept out (object_candidate) and the refined poses (camera_pose_refined).
void WriteCandidatesAndPoses(db::Database& db, const Mesh& mesh, int64_t building,
                             const MvcResult& r, const std::vector<int64_t>& camera_ids) {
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
}

// The stage_run message: what was made, kept out, refined and carried over.
std::string ProjectMessage(const ProjectResult& result, const MvcResult& r,
                           const ProjectOptions& options) {
  std::string poses;
  if (!r.poses.empty()) {
    std::vector<double> deg;
    for (const MvcPose& q : r.poses) deg.push_back(q.rotation_deg);
    std::nth_element(deg.begin(), deg.begin() + deg.size() / 2, deg.end());
    char buf[96];
    const size_t by_depth = static_cast<size_t>(
        std::count_if(r.poses.begin(), r.poses.end(), [](const MvcPose& q) { return q.by_depth; }));
    std::snprintf(buf, sizeof buf, "; %zu poses refined (median correction %.2f deg",
                  r.poses.size(), deg[deg.size() / 2]);
    poses = buf;
    if (by_depth) poses += "; " + std::to_string(by_depth) + " of them by their depth";
    poses += ")";
  }
  return std::to_string(result.objects) + " objects (" + options.mvc.mode +
         " multi-view consistency) over " + std::to_string(result.faces) + " faces, " +
         std::to_string(result.rejected) + " pieces kept out (object_candidate), " +
         std::to_string(result.structure_faces) + " faces of walls, floors and ceilings, " +
         std::to_string(result.instances) + " back-projected panorama instances" + poses +
         (result.carried
              ? "; " + std::to_string(result.carried) + " people's verdicts or classes carried over"
              : "") +
         (result.merges ? "; " + std::to_string(result.merges) + " people's merges made again"
                        : "") +
         (result.splits ? "; " + std::to_string(result.splits) + " people's splits made again"
                        : "") +
         (result.masks ? "; " + std::to_string(result.masks) + " people's drawn masks made again"
                       : "");
}

}  // namespace

ProjectResult RunProject(db::StageScope& scope, const ProjectOptions& options) {
  options.Check();
  db::Database& db = scope.db();
  const Mesh mesh = db::ReadMesh(db);
  const ProjectInputs in = ReadProjectInputs(db, options.mvc.RefinesByDepth());
  const std::vector<MvcPanorama>& panos = in.panoramas;
  const std::vector<int64_t>& camera_ids = in.camera_ids;
  const size_t instances = in.instances;
  // Nothing detected (the aggregate stage ran and found no instance): zero objects, so that the
  // rooms and later stages still run.
  Progress progress("project", "panorama passes", panos.size() * MvcPasses(options.mvc));
  const MvcResult r =
      instances == 0 ? MvcResult{} : MultiViewConsistency(mesh, panos, options.mvc, &progress);

  ProjectResult result;
  result.panoramas = panos.size();
  int64_t next_id = edits::FirstUnusedId(db, "object");  // before the old objects go
  edits::ReshapeCarrier reshapes(db);                    // people's drawn masks and added objects
  scope.ClearOutputs();  // the old objects' verdicts and classes wait in carried_edit
  // People's merges, splits, verdicts and relabels (sg3d serve, sg3d set, sg3d merge, sg3d split)
  // on the objects of an earlier run go to the new object that is the same thing (edits/carry.h).
  std::vector<int32_t> face_new(mesh.NumFaces(), -1);
  for (size_t k = 0; k < r.objects.size(); ++k) {
    for (uint32_t f : r.objects[k].faces) face_new[f] = static_cast<int32_t>(k);
  }
  edits::Carrier carrier(db, "object", std::move(face_new), static_cast<int32_t>(r.objects.size()),
                         &mesh);
  std::vector<std::string> cls(r.objects.size());
  for (size_t k = 0; k < r.objects.size(); ++k) {
    cls[k] = carrier.ClassOf(static_cast<int32_t>(k), r.objects[k].cls);
  }
  const int64_t building = db::ReadBuilding(db).id;
  db::Statement insert_object = db.Prepare(sql::kInsertProjectObject);
  db::BulkInsert upsert_face(db, sql::kUpsertFaceObjects, 2, sql::kUpsertFaceObjectsTail);
  std::vector<int64_t> object_ids;
  for (size_t k = 0; k < r.objects.size(); ++k) {
    const MvcObject& o = r.objects[k];
    const Mesh::Extent e = mesh.FaceSetExtent(o.faces);
    const Eigen::Vector3d c = e.box.center(), s = e.box.sizes();
    insert_object.Run(building, cls[k], o.score, c.x(), c.y(), c.z(), s.x(), s.y(), s.z(), e.area,
                      static_cast<int64_t>(o.views), next_id++);
    object_ids.push_back(db.LastInsertRowId());
    carrier.Record(static_cast<int32_t>(k), object_ids.back(), o.cls);
    for (uint32_t f : o.faces) upsert_face.Add(static_cast<int64_t>(f), object_ids.back());
    result.faces += o.faces.size();
  }
  upsert_face.Flush();
  // The walls, floors and ceilings, which no detection is needed for (the views' stuff labels).
  const std::vector<StructureClass> structure =
      instances == 0 ? StructureClasses(mesh) : r.structure;
  db::WriteFaceStructure(db, structure, "automatic");
  result.structure_faces = static_cast<size_t>(std::count_if(
      structure.begin(), structure.end(), [](StructureClass c) { return c != StructureClass::kNone; }));
  WriteCandidatesAndPoses(db, mesh, building, r, camera_ids);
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
  const edits::Carried again = carrier.Finish(&object_ids);
  result.carried = again.edits;
  result.merges = again.merges;
  result.splits = again.splits;
  result.masks = reshapes.Finish(mesh);
  result.objects = r.objects.size() - result.merges + result.splits;
  if (result.merges || result.splits || result.masks) {  // instances united, split, recast
    db::Statement n = db.Prepare(sql::kProjectInstanceCount);
    if (n.Step()) result.instances = n.Int(0);
  }
  result.rejected = r.rejected.size();
  result.refined_poses = r.poses.size();
  scope.Commit(options.ToJson(),
               static_cast<int64_t>(result.objects + result.instances + result.rejected +
                                    result.refined_poses),
               ProjectMessage(result, r, options));
  return result;
}

}  // namespace sg3d
