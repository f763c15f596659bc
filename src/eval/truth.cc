#include "eval/truth.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "db/bulk_insert.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "db/stage_scope.h"
#include "attributes/attributes_stage.h"
#include "pipeline/build.h"
#include "relations/relations_stage.h"
#include "raycast/raycast_scene.h"
#include "scan/room_labels.h"
#include "sql/truth_sql.h"
#include "util/error.h"
#include "util/rle.h"

namespace sg3d {

TruthResult BuildTruth(db::Database& db, const std::string& object_labels,
                       const std::vector<std::string>& classes) {
  const Mesh mesh = db::ReadMesh(db);
  // The same per-face format as the room labels: name, tab, second column (here the class).
  const RoomLabels labels = ReadRoomLabels(object_labels, mesh.NumFaces(), "class");
  // A label whose class is a structure class (wall, floor, ceiling, door, window) is the
  // building's structure, not an object: its faces go to face_structure.
  std::vector<std::optional<StructureClass>> structure(labels.names.size());
  {
    db::Statement known = db.Prepare(sql::kTruthClassKnown);
    for (size_t k = 0; k < labels.names.size(); ++k) {
      if (labels.categories[k].empty()) {
        Fail(object_labels, ": object '", labels.names[k],
             "' has no class (expected the object's name, a tab and its COCO class, or a "
             "structure class: wall, floor, ceiling, door, window)");
      }
      structure[k] = ParseStructureClass(labels.categories[k]);
      if (structure[k]) continue;
      known.BindAll(labels.categories[k]);
      if (!known.Step()) {
        Fail(object_labels, ": line ", labels.category_lines[k], ": '", labels.categories[k],
             "' is not a COCO class (the class table) nor a structure class (wall, floor, "
             "ceiling, door, window)");
      }
      if (!classes.empty() &&
          std::find(classes.begin(), classes.end(), labels.categories[k]) == classes.end()) {
        Fail(object_labels, ": line ", labels.category_lines[k], ": '", labels.categories[k],
             "' is not one of the annotation's classes");
      }
    }
  }
  std::vector<std::vector<uint32_t>> faces(labels.names.size());
  for (size_t f = 0; f < labels.face_room.size(); ++f) {
    if (labels.face_room[f] >= 0) faces[labels.face_room[f]].push_back(static_cast<uint32_t>(f));
  }

  db::StageScope scope(db, "truth", {{"truth", sql::kClearTruthOutputs}});
  scope.ClearOutputs();
  TruthResult result;
  const int64_t building = db::ReadBuilding(db).id;
  db::Statement insert = db.Prepare(sql::kTruthInsertObject);
  db::Statement name = db.Prepare(sql::kTruthObjectName);
  db::BulkInsert face_rows(db, sql::kTruthObjectFaces, 2, sql::kTruthObjectFacesTail);
  std::vector<int64_t> ids(faces.size(), 0);
  std::vector<int> face_object(mesh.NumFaces(), -1);
  std::vector<StructureClass> face_structure(mesh.NumFaces(), StructureClass::kNone);
  for (size_t k = 0; k < faces.size(); ++k) {
    if (structure[k]) {
      for (uint32_t f : faces[k]) face_structure[f] = *structure[k];
      continue;
    }
    const Mesh::Extent e = mesh.FaceSetExtent(faces[k]);
    const Eigen::Vector3d c = e.box.center(), s = e.box.sizes();
    insert.Run(building, labels.categories[k], c.x(), c.y(), c.z(), s.x(), s.y(), s.z(), e.area);
    ids[k] = db.LastInsertRowId();
    name.Run(ids[k], labels.names[k]);
    for (uint32_t f : faces[k]) {
      face_rows.Add(static_cast<int64_t>(f), ids[k]);
      face_object[f] = static_cast<int>(k);
    }
    ++result.objects;
  }
  face_rows.Flush();
  db::WriteFaceStructure(db, face_structure, "ground_truth");
  result.structure_faces = static_cast<size_t>(
      std::count_if(face_structure.begin(), face_structure.end(),
                    [](StructureClass c) { return c != StructureClass::kNone; }));

  // What each camera (panorama or pinhole image) shows of the objects, cast from its pose
  // (taken as true).
  const RaycastScene scene(mesh);
  db::Statement instance = db.Prepare(sql::kTruthInsertInstance);
  for (const db::PanoramaRow& p : db::ReadCameraImages(db)) {
    const std::vector<uint32_t> pixel =
        scene.LabelImage(p.world_from_camera, p.Model(), face_object);
    for (const auto& [label, rle] : EncodeLabels(pixel.data(), p.height, p.width)) {
      int x, y, w, h;
      rle.BoundingBox(&x, &y, &w, &h);
      const size_t k = label - 1;
      instance.Run(p.id, labels.categories[k], static_cast<int64_t>(rle.Area()), x, y, w, h,
                   RleToString(rle), ids[k]);
      ++result.instances;
    }
    ++result.panoramas;
  }
  db.Exec(sql::kTruthRooms);
  // Each panorama's true room: the room of the floor straight below it (the first hit of a
  // ray cast down), as a person placing it on the plan would.
  {
    std::map<uint32_t, int64_t> room_of_face;
    for (const auto& [room, faces] : db::ReadRoomFaces(db)) {
      for (uint32_t f : faces) room_of_face[f] = room;
    }
    db::Statement place = db.Prepare(sql::kTruthCameraRoom);
    for (const db::PanoramaRow& p : db::ReadCameraImages(db)) {
      Ray down;
      down.origin = p.world_from_camera.position.cast<float>();
      down.direction = -Eigen::Vector3f::UnitZ();
      RayHit hit;
      scene.FirstHits(&down, 1, &hit);
      const auto r = room_of_face.find(hit.face);
      if (hit.face != kInvalidFace && r != room_of_face.end()) place.Run(p.id, r->second);
    }
  }
  db::Statement rooms = db.Prepare(sql::kTruthRoomCount);
  rooms.Step();
  result.rooms = static_cast<size_t>(rooms.Int(0));
  nlohmann::json parameters{{"objects", object_labels}};
  if (!classes.empty()) parameters["classes"] = classes;
  scope.Commit(parameters.dump(), static_cast<int64_t>(result.objects + result.instances),
               std::to_string(result.objects) + " true objects, " +
                   std::to_string(result.instances) + " true panorama instances, " +
                   std::to_string(result.rooms) + " true rooms" +
                   (result.structure_faces
                        ? ", " + std::to_string(result.structure_faces) + " structure faces"
                        : ""));
  return result;
}

size_t CompleteTruth(db::Database& db) {
  RunStage(db, "attributes", &RunAttributes, AttributesOptions{});
  return RunStage(db, "relations", &RunRelations, RelationsOptions{}).object_pairs;
}

TruthDatabaseResult WriteTruthDatabase(const std::string& db_path, IngestOptions ingest,
                                       std::string object_labels) {
  ingest.annotated_rooms = ingest.source.format != "native";
  ingest.Check();
  if (object_labels.empty() && ingest.source.format == "native") {
    Fail("--objects: a native scan needs its per-face object label file");
  }
  if (std::filesystem::exists(db_path)) {
    Fail(db_path, ": exists; a ground truth is written whole into a new file");
  }
  TruthDatabaseResult r;
  try {
    auto db = db::Database::Open(db_path, db::Database::Mode::kCreate);
    r.ingested = RunStage(*db, "ingest", &RunIngest, ingest);
    if (object_labels.empty()) {
      if (r.ingested.truth_objects_file.empty()) {
        Fail(ingest.scan_dir, ": the ", ingest.source.format,
             " reader found no object annotations (give --objects FILE)");
      }
      object_labels = r.ingested.truth_objects_file;
    }
    r.truth = BuildTruth(*db, object_labels, r.ingested.truth_classes);
    CompleteTruth(*db);
  } catch (...) {  // no half-made ground truth left behind
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path + suffix);
    throw;
  }
  return r;
}

}  // namespace sg3d
