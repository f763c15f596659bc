#include "datasets/ingest.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "db/mesh_store.h"
#include "scan/image_header.h"
#include "scan/mesh_io.h"
#include "scan/room_labels.h"
#include "sql/datasets_sql.h"
#include "util/checksum.h"
#include "util/error.h"
#include "util/json_fields.h"

namespace sg3d {

void IngestOptions::Check() const {
  if (scan_dir.empty()) Fail("ingest: needs a scan folder (SCAN)");
  source.Check();
}

std::string IngestOptions::ToJson() const {
  nlohmann::json j{{"format", source.format},
                   {"quaternion_tolerance", source.quaternion_tolerance},
                   {"check_images", check_images}};
  if (!source.building.empty()) j["building"] = source.building;
  if (annotated_rooms) j["annotated_rooms"] = true;
  return j.dump();
}

IngestOptions IngestOptions::FromJson(const std::string& text) {
  const json_fields::OptionsJson j("ingest options", text);
  IngestOptions o;
  j.Get("format", &o.source.format);
  j.Get("quaternion_tolerance", &o.source.quaternion_tolerance);
  j.Get("check_images", &o.check_images);
  j.Get("building", &o.source.building);
  j.Get("annotated_rooms", &o.annotated_rooms);
  return o;
}

namespace {

void CheckImage(const Scan& scan, const ScanCamera& cam, const char* list, size_t i) {
  const ImageHeader h = ReadImageHeader(cam.path);
  if (h.width != cam.width || h.height != cam.height) {
    Fail(scan.json_path, ": ", list, "[", i, "]: image '", cam.file, "' is ", h.width, "x",
         h.height, " but width and height say ", cam.width, "x", cam.height);
  }
  if (!h.complete) {
    Fail(scan.json_path, ": ", list, "[", i, "]: image '", cam.file, "' is cut short (no ",
         h.format == "png" ? "IEND chunk" : "end-of-image marker", " at its end)");
  }
}

void InsertCamera(db::Statement& insert, int64_t building_id, const ScanCamera& cam) {
  const bool pinhole = cam.intrinsics.has_value();
  double fov_h = 360.0, fov_v = 180.0;
  std::optional<double> fx, fy, cx, cy, k1, k2, p1, p2, k3;
  if (pinhole) {
    const auto& k = *cam.intrinsics;
    const PinholeModel model = k.Model(cam.width, cam.height);
    if (k.distortion.Any()) {
      k1 = k.distortion.k1, k2 = k.distortion.k2, p1 = k.distortion.p1;
      p2 = k.distortion.p2, k3 = k.distortion.k3;
    }
    fov_h = model.FovX() * 180.0 / M_PI;
    fov_v = model.FovY() * 180.0 / M_PI;
    fx = k.fx;
    fy = k.fy;
    cx = k.cx;
    cy = k.cy;
  }
  const Pose& p = cam.world_from_camera;
  insert.Run(building_id, cam.name, pinhole ? "pinhole" : "equirectangular", cam.width, cam.height,
             fx, fy, cx, cy, fov_h, fov_v, p.position.x(), p.position.y(), p.position.z(),
             p.rotation.w(), p.rotation.x(), p.rotation.y(), p.rotation.z(),
             std::filesystem::absolute(cam.path).string(), FileChecksum(cam.path), k1, k2, p1, p2,
             k3,
             cam.depth_path.empty()
                 ? std::optional<std::string>()
                 : std::optional<std::string>(std::filesystem::absolute(cam.depth_path).string()));
}

}  // namespace

int64_t WriteScanRows(db::Database& db, const Scan& scan, const Mesh& mesh) {
  Eigen::Vector3d lo, hi;
  mesh.Bounds(&lo, &hi);
  const Eigen::Vector3d center = 0.5 * (lo + hi), size = hi - lo;
  db.Prepare(sql::kInsertBuilding)
      .Run(scan.name, std::filesystem::absolute(scan.dir).string(), scan.format,
           FileChecksum(scan.json_path), center.x(), center.y(), center.z(), size.x(), size.y(),
           size.z());
  const int64_t building_id = db.LastInsertRowId();
  db::WriteMesh(db, building_id, mesh, std::filesystem::absolute(scan.mesh_path).string());
  db::Statement insert = db.Prepare(sql::kInsertCamera);
  for (const auto& cam : scan.panoramas) InsertCamera(insert, building_id, cam);
  for (const auto& cam : scan.images) InsertCamera(insert, building_id, cam);
  return building_id;
}

IngestResult RunIngest(db::StageScope& scope, const IngestOptions& options) {
  options.Check();
  db::Database& db = scope.db();

  // Read and validate everything first: the database is touched only once all is known good.
  Scan scan = ReadSource(options.scan_dir, options.source);
  for (const std::string& note : scan.notes) std::fprintf(stderr, "ingest: %s\n", note.c_str());
  if (options.annotated_rooms) {
    if (!scan.truth_rooms_file) {
      Fail(options.scan_dir, ": the ", options.source.format,
           " reader found no annotated rooms (a ground truth needs them)");
    }
    scan.rooms_file = scan.truth_rooms_file;
  }
  if (scan.panoramas.empty() && scan.images.empty()) {
    Fail(scan.json_path, ": panoramas: the scan has no cameras");
  }
  if (options.check_images) {
    for (size_t i = 0; i < scan.panoramas.size(); ++i) {
      CheckImage(scan, scan.panoramas[i], "panoramas", i);
    }
    for (size_t i = 0; i < scan.images.size(); ++i) CheckImage(scan, scan.images[i], "images", i);
  }
  const Mesh mesh = ReadScanMesh(scan);
  const MeshReport report = ValidateMesh(mesh, scan.mesh_path);
  RoomLabels rooms;
  if (scan.rooms_file) rooms = ReadRoomLabels(*scan.rooms_file, mesh.NumFaces());
  {
    db::Statement known = db.Prepare(sql::kIngestSceneCategory);
    for (size_t r = 0; r < rooms.names.size(); ++r) {
      if (rooms.categories[r].empty()) continue;
      known.BindAll(rooms.categories[r]);
      if (!known.Step()) {
        Fail(*scan.rooms_file, ": line ", rooms.category_lines[r], ": scene category '",
             rooms.categories[r], "' of room '", rooms.names[r],
             "' is not one of sg3d's (docs/ROOMS.md; the scene_category table)");
      }
    }
  }
  IngestResult result;
  // People's edits on the old objects and rooms wait for the stages that make the new ones; they
  // name faces, so they are kept only if the mesh is the same one.
  std::optional<std::string> old_mesh;
  if (db.Prepare(sql::kIngestHasMesh).Step()) old_mesh = db::StoredMeshChecksum(db);
  scope.ClearOutputs();
  result.building_id = WriteScanRows(db, scan, mesh);
  if (old_mesh != db::MeshChecksum(mesh)) db.RunScript(sql::kIngestDropEdits);
  // The scan's rooms (source 'scan'): the rooms stage keeps them instead of segmenting.
  if (!rooms.names.empty()) {
    std::vector<int64_t> ids;
    db::Statement insert_room = db.Prepare(sql::kIngestRoom);
    for (size_t r = 0; r < rooms.names.size(); ++r) {
      const std::string& category = rooms.categories[r];
      insert_room.Run(result.building_id, rooms.names[r],
                      category.empty() ? std::nullopt : std::optional<std::string>(category));
      ids.push_back(db.LastInsertRowId());
    }
    db::Statement insert_face = db.Prepare(sql::kIngestFaceRoom);
    for (size_t f = 0; f < rooms.face_room.size(); ++f) {
      if (rooms.face_room[f] >= 0)
        insert_face.Run(static_cast<int64_t>(f), ids[rooms.face_room[f]]);
    }
    result.rooms = rooms.names.size();
  }
  result.truth_objects_file = scan.truth_objects_file.value_or("");
  result.truth_classes = scan.truth_classes;
  result.panoramas = scan.panoramas.size();
  result.images = scan.images.size();
  result.vertices = mesh.NumVertices();
  result.faces = mesh.NumFaces();
  result.degenerate_faces = report.degenerate_faces;
  scope.Commit(options.ToJson(), static_cast<int64_t>(2 + result.panoramas + result.images),
               std::to_string(result.faces) + " faces (" + std::to_string(result.degenerate_faces) +
                   " degenerate), " + std::to_string(result.panoramas) + " panoramas, " +
                   std::to_string(result.images) + " images");
  return result;
}

}  // namespace sg3d
