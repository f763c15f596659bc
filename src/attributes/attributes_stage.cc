#include "attributes/attributes_stage.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "attributes/shape.h"
#include "db/bulk_insert.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "geometry/floors.h"
#include "sql/attributes_sql.h"
#include "util/error.h"
#include "util/json_fields.h"

namespace sg3d {

void AttributesOptions::Check() const {
  if (!(voxel_size >= 0.01 && voxel_size <= 10.0)) {
    Fail("attributes: --voxel-size must be in [0.01, 10] m, got ", voxel_size);
  }
}

std::string AttributesOptions::ToJson() const {
  return nlohmann::json{{"voxel_size", voxel_size}}.dump();
}

AttributesOptions AttributesOptions::FromJson(const std::string& text) {
  AttributesOptions o;
  json_fields::OptionsJson("attributes options", text).Get("voxel_size", &o.voxel_size);
  return o;
}

namespace {

struct Node {
  int64_t id = 0;
  std::vector<uint32_t> faces;
  std::optional<double> z_floor, z_ceiling;  // rooms only
  // Results.
  Eigen::AlignedBox3d box;
  OrientedBox obb;
  double volume = 0, floor_area = 0, surface_area = 0;
  std::vector<int64_t> voxels;
};

// Each node's faces of `sets` (db::ReadObjectFaces / ReadRoomFaces), those inside the mesh.
void AssignFaces(const std::map<int64_t, std::vector<uint32_t>>& sets, std::vector<Node>* nodes,
                 size_t num_faces) {
  for (Node& n : *nodes) {
    auto it = sets.find(n.id);
    if (it == sets.end()) continue;
    for (uint32_t f : it->second) {
      if (f < num_faces) n.faces.push_back(f);
    }
  }
}

void Box(const Mesh& mesh, Node* n) {
  const Mesh::Extent e = mesh.FaceSetExtent(n->faces);
  n->box = e.box;
  n->surface_area = e.area;
}

// A room's floor area: the area of its upward faces at its storey's walking surface (exact
// for any plan shape, L-shaped included); its volume: floor area × storey height (floor to
// ceiling; the room's own height where the ceiling is unknown).
void RoomMeasures(const Mesh& mesh, Node* n) {
  if (n->faces.empty()) return;
  const double z_floor = n->z_floor.value_or(n->box.min().z());
  for (uint32_t f : n->faces) {
    if (IsFloorFace(mesh, f, z_floor)) n->floor_area += mesh.FaceArea(f);
  }
  const double height =
      n->z_ceiling && n->z_floor ? *n->z_ceiling - *n->z_floor : n->box.sizes().z();
  n->volume = n->floor_area * height;
}

}  // namespace

AttributesResult RunAttributes(db::StageScope& scope, const AttributesOptions& options) {
  options.Check();
  db::Database& db = scope.db();
  const Mesh mesh = db::ReadMesh(db);
  std::vector<Node> objects, rooms;
  {
    db::Statement s = db.Prepare(sql::kAttrObjects);
    while (s.Step()) objects.emplace_back().id = s.Int(0);
    db::Statement r = db.Prepare(sql::kAttrRooms);
    while (r.Step()) {
      Node n;
      n.id = r.Int(0);
      n.z_floor = r.OptDouble(1);
      n.z_ceiling = r.OptDouble(2);
      rooms.push_back(std::move(n));
    }
  }
  AssignFaces(db::ReadObjectFaces(db), &objects, mesh.NumFaces());
  AssignFaces(db::ReadRoomFaces(db), &rooms, mesh.NumFaces());
  const double s = options.voxel_size;
  tbb::parallel_for(size_t{0}, objects.size(), [&](size_t i) {
    Node& n = objects[i];
    if (n.faces.empty()) return;
    Box(mesh, &n);
    const std::vector<Eigen::Vector3d> pts = FaceVertices(mesh, n.faces);
    n.obb = UprightOrientedBox(pts);
    n.volume = ConvexHullVolume(pts);
    n.floor_area = FootprintArea(pts);
    n.voxels = SurfaceVoxels(mesh, n.faces, s);
  });
  tbb::parallel_for(size_t{0}, rooms.size(), [&](size_t i) {
    Node& n = rooms[i];
    if (n.faces.empty()) return;
    Box(mesh, &n);
    RoomMeasures(mesh, &n);
    n.voxels = SurfaceVoxels(mesh, n.faces, s);
  });
  std::vector<Eigen::Vector3d> all(mesh.NumVertices());
  for (size_t v = 0; v < all.size(); ++v) all[v] = mesh.Vertex(v);
  const double building_volume = ConvexHullVolume(all);
  Eigen::AlignedBox3d building_box;
  for (const auto& p : all) building_box.extend(p);

  AttributesResult result;
  scope.ClearOutputs();
  const int64_t building = db::ReadBuilding(db).id;
  db.Prepare(sql::kInsertVoxelGrid).Run(building, s);

  db::BulkInsert voxels(db, sql::kInsertVoxels, 5);
  auto write_voxels = [&](const char* type, const Node& n) {
    for (int64_t key : n.voxels) {
      int64_t i, j, k;
      DecodeVoxelKey(key, &i, &j, &k);
      voxels.Add(type, n.id, i, j, k);
    }
    result.voxels += n.voxels.size();
  };
  db::Statement update_object = db.Prepare(sql::kUpdateObjectAttributes);
  for (const Node& n : objects) {
    if (n.faces.empty()) continue;
    const Eigen::Vector3d c = n.box.center(), z = n.box.sizes();
    const OrientedBox& o = n.obb;
    update_object.Run(n.id, c.x(), c.y(), c.z(), z.x(), z.y(), z.z(), o.center.x(), o.center.y(),
                      o.center.z(), o.size.x(), o.size.y(), o.size.z(), o.world_from_box.w(),
                      o.world_from_box.x(), o.world_from_box.y(), o.world_from_box.z(), n.volume,
                      n.floor_area, n.surface_area, static_cast<int64_t>(n.voxels.size()));
    write_voxels("object", n);
    ++result.objects;
  }
  voxels.Flush();
  db::Statement update_room = db.Prepare(sql::kUpdateRoomAttributes);
  double floor_area = 0;
  for (const Node& n : rooms) {
    if (n.faces.empty()) continue;
    const Eigen::Vector3d c = n.box.center(), z = n.box.sizes();
    update_room.Run(n.id, c.x(), c.y(), c.z(), z.x(), z.y(), z.z(), n.floor_area, n.volume,
                    static_cast<int64_t>(n.voxels.size()));
    write_voxels("room", n);
    floor_area += n.floor_area;
    ++result.rooms;
  }
  voxels.Flush();
  if (!building_box.isEmpty()) {
    const Eigen::Vector3d c = building_box.center(), z = building_box.sizes();
    db.Prepare(sql::kUpdateBuildingAttributes)
        .Run(building, c.x(), c.y(), c.z(), z.x(), z.y(), z.z(),
             rooms.empty() ? std::optional<double>() : std::optional<double>(floor_area),
             building_volume);
  }
  db.Prepare(sql::kInferBuildingFunction).Run(building);
  scope.Commit(options.ToJson(),
               static_cast<int64_t>(result.objects + result.rooms + result.voxels),
               std::to_string(result.objects) + " objects, " + std::to_string(result.rooms) +
                   " rooms, " + std::to_string(result.voxels) + " voxels");
  return result;
}

}  // namespace sg3d
