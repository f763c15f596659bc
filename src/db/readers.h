// Typed readers for rows that several libraries read: the panoramas with their poses, the
// instances of one panorama, the faces of each object. No caller indexes the columns of a
// SELECT written in another file: each statement and its column order live in
// src/db/readers.sql next to the one function that reads it.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "db/database.h"
#include "geometry/structure.h"
#include "geometry/camera.h"
#include "util/rle.h"

namespace sg3d::db {

// The database's building (a database holds one; a catalogue's first).
struct BuildingRow {
  int64_t id = 0;
  std::string name, source_path, source_format;
};
// Fails naming the database when there is none: "no building (run ingest first)".
BuildingRow ReadBuilding(Database& db);

// The id of the camera named `id_or_name`, else of the one with that id: the one resolver of
// every command and SQL function that takes a camera. Fails naming the database and the text.
int64_t FindCamera(Database& db, const std::string& id_or_name);

// A camera with its image and registered pose: an equirectangular panorama (width = 2 ×
// height), or a posed pinhole image (`pinhole` set) where ReadCameraImages read it.
struct PanoramaRow {
  int64_t id = 0;
  std::string name;
  int width = 0, height = 0;   // pixels
  std::string image_path;      // absolute, as ingest stored it
  std::string image_checksum;  // FNV-1a 64 of the file at ingest, hex; "" if none recorded
  Pose world_from_camera;      // world frame, metres
  // The pose the project stage refined against the mesh (camera_pose_refined), if it did.
  std::optional<Pose> refined;
  std::optional<PinholeModel> pinhole;  // its lens; none for a panorama
  CameraModel Model() const;            // the image's projection
};

// Every panorama, by id.
std::vector<PanoramaRow> ReadPanoramas(Database& db);
// Every camera, panoramas and pinhole images alike, by id: what the pipeline's stages frame,
// detect on, aggregate, cast and score.
std::vector<PanoramaRow> ReadCameraImages(Database& db);

// A pano_instance row with its mask decoded over its panorama.
struct InstanceRow {
  int64_t id = 0;
  std::string cls;
  std::optional<double> score;       // none for ground truth
  Rle mask;                          // panorama-sized
  std::optional<int64_t> object_id;  // the 3D object it shows (project, ground truth)
};

// Reads the instances of one panorama and stage, by id, with one prepared statement.
// A malformed mask fails naming the database, the row and the column.
class InstanceReader {
 public:
  explicit InstanceReader(Database& db);
  std::vector<InstanceRow> Of(const PanoramaRow& panorama, std::string_view stage);
  std::vector<InstanceRow> Of(int64_t camera_id, int width, int height, std::string_view stage);

 private:
  Database& db_;
  Statement statement_;
};

// The mesh faces of each object (face_segment.object_id) or room (face_segment.room_id),
// ascending, by id. Face ids are as stored: callers check them against their mesh.
std::map<int64_t, std::vector<uint32_t>> ReadObjectFaces(Database& db);
std::map<int64_t, std::vector<uint32_t>> ReadRoomFaces(Database& db);

// Per face of a mesh of `faces` faces, its structure class (table face_structure, schema 12
// on); kNone where there is no row, for every face of an older database. Rows naming a face
// the mesh lacks are ignored.
std::vector<StructureClass> ReadFaceStructure(Database& db, size_t faces);

// Replaces the rows of `source` ('automatic', 'ground_truth') by `classes` (kNone: no row);
// a face with a row of another source keeps it. In the caller's transaction.
void WriteFaceStructure(Database& db, const std::vector<StructureClass>& classes,
                        const std::string& source);

}  // namespace sg3d::db
