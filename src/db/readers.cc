#include "db/readers.h"

#include <cstdint>
#include <map>

#include "db/bulk_insert.h"
#include "db/pose_columns.h"
#include "sql/readers_sql.h"
#include "util/error.h"

namespace sg3d::db {

int64_t FindCamera(Database& db, const std::string& id_or_name) {
  Statement s = db.Prepare(sql::kFindCamera);
  s.BindAll(id_or_name);
  if (!s.Step()) Fail(db.path(), ": no camera with id or name '", id_or_name, "'");
  return s.Int(0);
}

BuildingRow ReadBuilding(Database& db) {
  Statement s = db.Prepare(sql::kReadBuilding);
  if (!s.Step()) Fail(db.path(), ": no building (run ingest first)");
  return {s.Int(0), s.Text(1), s.Text(2), s.Text(3)};
}

CameraModel PanoramaRow::Model() const {
  if (pinhole) return *pinhole;
  return EquirectangularModel(width, height);
}

namespace {

std::vector<PanoramaRow> ReadCameraRows(Database& db, bool every_camera) {
  std::vector<PanoramaRow> out;
  Statement s = db.Prepare(!every_camera              ? sql::kReadPanoramas
                           : db.SchemaVersion() >= 11 ? sql::kReadCameras
                                                      : sql::kReadCamerasBeforeLenses);
  while (s.Step()) {
    PanoramaRow p;
    p.id = s.Int(0);
    p.name = s.Text(1);
    p.width = static_cast<int>(s.Int(2));
    p.height = static_cast<int>(s.Int(3));
    p.image_path = s.Text(4);
    p.world_from_camera = PoseColumns(s, 5);
    p.image_checksum = s.Text(12);
    if (every_camera && s.Text(13) == "pinhole") {
      auto value = [&](int column) {
        const std::optional<double> v = s.OptDouble(column);
        if (!v) Fail(db.path(), ": camera ", p.id, ": pinhole camera without intrinsics");
        return *v;
      };
      Distortion d;
      d.k1 = s.OptDouble(18).value_or(0);
      d.k2 = s.OptDouble(19).value_or(0);
      d.p1 = s.OptDouble(20).value_or(0);
      d.p2 = s.OptDouble(21).value_or(0);
      d.k3 = s.OptDouble(22).value_or(0);
      p.pinhole = PinholeModel(p.width, p.height, value(14), value(15), value(16), value(17), d);
    }
    out.push_back(std::move(p));
  }
  if (db.SchemaVersion() >= 5) {
    std::map<int64_t, Pose> refined;
    Statement r = db.Prepare(sql::kReadRefinedPoses);
    while (r.Step()) refined[r.Int(0)] = PoseColumns(r, 1);
    for (PanoramaRow& p : out) {
      auto it = refined.find(p.id);
      if (it != refined.end()) p.refined = it->second;
    }
  }
  return out;
}

}  // namespace

std::vector<PanoramaRow> ReadPanoramas(Database& db) { return ReadCameraRows(db, false); }

std::vector<PanoramaRow> ReadCameraImages(Database& db) { return ReadCameraRows(db, true); }

InstanceReader::InstanceReader(Database& db)
    : db_(db), statement_(db.Prepare(sql::kReadInstances)) {}

std::vector<InstanceRow> InstanceReader::Of(const PanoramaRow& p, std::string_view stage) {
  return Of(p.id, p.width, p.height, stage);
}

std::vector<InstanceRow> InstanceReader::Of(int64_t camera_id, int width, int height,
                                            std::string_view stage) {
  std::vector<InstanceRow> out;
  statement_.BindAll(camera_id, stage);
  while (statement_.Step()) {
    InstanceRow r;
    r.id = statement_.Int(0);
    r.cls = statement_.Text(1);
    r.score = statement_.OptDouble(2);
    try {
      r.mask = RleFromString(statement_.Text(3), height, width);
    } catch (const Error& e) {
      Fail(db_.path(), ": pano_instance ", r.id, ": mask_rle: ", e.what());
    }
    r.object_id = statement_.OptInt(4);
    out.push_back(std::move(r));
  }
  return out;
}

namespace {

std::map<int64_t, std::vector<uint32_t>> FaceSets(Database& db, std::string_view sql) {
  std::map<int64_t, std::vector<uint32_t>> out;
  Statement s = db.Prepare(sql);
  while (s.Step()) {
    const int64_t f = s.Int(0);
    // A negative id would wrap to a valid-looking face: leave it out.
    if (f >= 0 && f <= static_cast<int64_t>(UINT32_MAX)) {
      out[s.Int(1)].push_back(static_cast<uint32_t>(f));
    }
  }
  return out;
}

}  // namespace

std::map<int64_t, std::vector<uint32_t>> ReadObjectFaces(Database& db) {
  return FaceSets(db, sql::kReadObjectFaces);
}

std::map<int64_t, std::vector<uint32_t>> ReadRoomFaces(Database& db) {
  return FaceSets(db, sql::kReadRoomFaces);
}

std::vector<StructureClass> ReadFaceStructure(Database& db, size_t faces) {
  std::vector<StructureClass> out(faces, StructureClass::kNone);
  if (db.SchemaVersion() < 12) return out;
  Statement s = db.Prepare(sql::kReadFaceStructure);
  while (s.Step()) {
    const int64_t f = s.Int(0);
    const std::optional<StructureClass> c = ParseStructureClass(s.Text(1));
    if (f >= 0 && static_cast<size_t>(f) < faces && c) out[f] = *c;
  }
  return out;
}

void WriteFaceStructure(Database& db, const std::vector<StructureClass>& classes,
                        const std::string& source) {
  db.Prepare(sql::kClearFaceStructure).Run(source);
  BulkInsert insert(db, sql::kInsertFaceStructure, 3, sql::kInsertFaceStructureTail);
  for (size_t f = 0; f < classes.size(); ++f) {
    if (classes[f] == StructureClass::kNone) continue;
    insert.Add(static_cast<long long>(f), std::string(StructureClassName(classes[f])), source);
  }
  insert.Flush();
}

}  // namespace sg3d::db
