#include "rooms/rooms_stage.h"

#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "db/bulk_insert.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "edits/carry.h"
#include "edits/edit.h"
#include "rooms/category.h"
#include "sql/rooms_sql.h"
#include "util/error.h"
#include "util/majority.h"
#include "util/json_fields.h"

namespace sg3d {

std::string RoomsOptions::ToJson() const {
  const SegmentOptions& s = segment;
  return nlohmann::json{{"histogram_bin", s.histogram_bin},
                        {"min_floor_share", s.min_floor_share},
                        {"min_storey_height", s.min_storey_height},
                        {"cell", s.cell},
                        {"wall_band", {s.wall_band_low, s.wall_band_high}},
                        {"wall_band_ceiling_share", s.wall_band_ceiling_share},
                        {"passage_width", s.passage_width},
                        {"min_room_area", s.min_room_area},
                        {"floor_closing", s.floor_closing}}
      .dump();
}

RoomsOptions RoomsOptions::FromJson(const std::string& text) {
  const json_fields::OptionsJson j("rooms options", text);
  RoomsOptions o;
  SegmentOptions& s = o.segment;
  j.Get("histogram_bin", &s.histogram_bin);
  j.Get("min_floor_share", &s.min_floor_share);
  j.Get("min_storey_height", &s.min_storey_height);
  j.Get("cell", &s.cell);
  std::vector<double> band = {s.wall_band_low, s.wall_band_high};
  j.Get("wall_band", &band);
  if (band.size() != 2) Fail("rooms options: wall_band: expected [low, high], metres");
  s.wall_band_low = band[0], s.wall_band_high = band[1];
  j.Get("wall_band_ceiling_share", &s.wall_band_ceiling_share);
  j.Get("passage_width", &s.passage_width);
  j.Get("min_room_area", &s.min_room_area);
  j.Get("floor_closing", &s.floor_closing);
  return o;
}

namespace {

// Footprint extents, free floor area (m) and doors of each room from its free-space cells:
// a room opens into each room whose free cells touch its own (through a doorway).
void Geometry(const RoomSegmentation& s, std::vector<RoomEvidence>* evidence) {
  std::vector<Eigen::AlignedBox2d> boxes(s.NumRooms());
  std::vector<std::set<int32_t>> neighbours(s.NumRooms());
  for (const FloorGrid& g : s.grids) {
    auto at = [&](int i, int j) { return g.region[static_cast<size_t>(j) * g.width + i]; };
    for (int j = 0; j < g.height; ++j) {
      for (int i = 0; i < g.width; ++i) {
        const int32_t r = at(i, j);
        if (r < 0) continue;
        boxes[r].extend(Eigen::Vector2d(g.x0 + i * g.cell, g.y0 + j * g.cell));
        boxes[r].extend(Eigen::Vector2d(g.x0 + (i + 1) * g.cell, g.y0 + (j + 1) * g.cell));
        (*evidence)[r].area += g.cell * g.cell;
        for (const int32_t q :
             {i + 1 < g.width ? at(i + 1, j) : -1, j + 1 < g.height ? at(i, j + 1) : -1}) {
          if (q >= 0 && q != r) {
            neighbours[r].insert(q);
            neighbours[q].insert(r);
          }
        }
      }
    }
  }
  for (size_t r = 0; r < boxes.size(); ++r) {
    (*evidence)[r].doors = static_cast<int>(neighbours[r].size());
    if (boxes[r].isEmpty()) continue;
    const Eigen::Vector2d size = boxes[r].sizes();
    (*evidence)[r].long_side = size.maxCoeff();
    (*evidence)[r].short_side = size.minCoeff();
  }
}

// Per room, the classes its panoramas' aggregated instances show more often than its objects
// hold: the most any one of its panoramas shows, less its objects of the class.
void Fixtures(db::Database& db, const RoomSegmentation& seg, std::vector<RoomEvidence>* evidence) {
  std::vector<std::map<std::string, double>> most(seg.NumRooms());
  db::Statement s = db.Prepare(sql::kRoomsPanoramaClasses);
  while (s.Step()) {
    const int32_t r = seg.RoomAt({s.Double(0), s.Double(1), s.Double(2)});
    if (r < 0) continue;
    double& m = most[r][s.Text(3)];
    m = std::max(m, static_cast<double>(s.Int(4)));
  }
  for (size_t r = 0; r < most.size(); ++r) {
    for (const auto& [cls, n] : most[r]) {
      const auto it = (*evidence)[r].counts.find(cls);
      const double held = it == (*evidence)[r].counts.end() ? 0.0 : std::round(it->second);
      if (n > held) (*evidence)[r].fixtures[cls] = n - held;
    }
  }
}

// Rooms given with the scan (their ids in `given_ids`, by index), else automatic segmentation.
RoomSegmentation ReadOrSegmentRooms(db::Database& db, const Mesh& mesh, const RoomsOptions& options,
                                    std::vector<int64_t>* given_ids) {
  std::map<int64_t, int32_t> given_index;
  {
    db::Statement s = db.Prepare(sql::kRoomsGiven);
    while (s.Step()) {
      given_index[s.Int(0)] = static_cast<int32_t>(given_ids->size());
      given_ids->push_back(s.Int(0));
    }
  }
  if (given_ids->empty()) return SegmentRooms(mesh, options.segment);
  std::vector<int32_t> labels(mesh.NumFaces(), -1);
  db::Statement s = db.Prepare(sql::kRoomsGivenFaces);
  while (s.Step()) {
    const int64_t f = s.Int(0);
    if (f >= 0 && f < static_cast<int64_t>(labels.size())) labels[f] = given_index[s.Int(1)];
  }
  return RoomsFromLabels(mesh, labels, static_cast<int>(given_ids->size()), options.segment);
}

// Each object's parent room (the room holding most of its faces; −1: none) and what the
// objects say of each room's category.
struct ObjectPlaces {
  std::vector<int64_t> ids;
  std::vector<int32_t> room;           // per object
  std::vector<RoomEvidence> evidence;  // per room: the objects' classes, by score
  double held = 0;                     // the score of all objects placed
};

ObjectPlaces PlaceObjects(db::Database& db, const Mesh& mesh, const RoomSegmentation& seg) {
  ObjectPlaces out;
  std::vector<std::string> object_class;
  std::vector<double> object_score;
  std::map<int64_t, size_t> object_index;
  {
    db::Statement s = db.Prepare(sql::kRoomsObjects);
    while (s.Step()) {
      object_index[s.Int(0)] = out.ids.size();
      out.ids.push_back(s.Int(0));
      object_class.push_back(s.Text(1));
      object_score.push_back(s.OptDouble(2).value_or(1.0));
    }
  }
  std::vector<std::map<int32_t, size_t>> votes(out.ids.size());
  {
    db::Statement s = db.Prepare(sql::kRoomsObjectFaces);
    while (s.Step()) {
      const int64_t f = s.Int(0);
      if (f < 0 || f >= static_cast<int64_t>(mesh.NumFaces()) || seg.face_room[f] < 0) continue;
      ++votes[object_index[s.Int(1)]][seg.face_room[f]];
    }
  }
  out.room.resize(out.ids.size());
  out.evidence.resize(seg.NumRooms());
  for (size_t o = 0; o < out.ids.size(); ++o) {
    out.room[o] = Majority<int32_t>(votes[o], -1);
    if (out.room[o] >= 0) {
      out.evidence[out.room[o]].counts[object_class[o]] += object_score[o];
      out.held += object_score[o];
    }
  }
  return out;
}

}  // namespace

RoomsResult RunRooms(db::StageScope& scope, const RoomsOptions& options) {
  options.Check();
  db::Database& db = scope.db();
  const Mesh mesh = db::ReadMesh(db);
  RoomsResult result;

  std::vector<int64_t> given_ids;  // rooms given with the scan, by their index
  const RoomSegmentation seg = ReadOrSegmentRooms(db, mesh, options, &given_ids);
  result.given = !given_ids.empty();
  if (seg.floors.empty()) Fail(db.path(), ": no floor found (no upward-facing surfaces)");

  const ObjectPlaces objects = PlaceObjects(db, mesh, seg);
  std::vector<RoomEvidence> evidence = objects.evidence;
  Geometry(seg, &evidence);
  Fixtures(db, seg, &evidence);
  const double rate = BuildingDetectionRate(objects.held, seg.NumRooms());
  for (RoomEvidence& e : evidence) e.detection_rate = rate;

  int64_t next_id = edits::FirstUnusedId(db, "room");  // before the old rooms go
  scope.ClearOutputs();  // people's categories and names on the old rooms wait in carried_edit
  // People's merges of earlier automatic rooms, and categories and names set on them, go to the
  // new room that is the same space (edits/carry.h); rooms given with the scan replay no merge.
  edits::Carrier carrier(db, "room", seg.face_room, static_cast<int32_t>(seg.NumRooms()), &mesh,
                         /*replay=*/!result.given);
  const int64_t building = db::ReadBuilding(db).id;
  std::vector<int64_t> floor_ids;
  db::Statement insert_floor = db.Prepare(sql::kRoomsInsertFloor);
  for (size_t f = 0; f < seg.floors.size(); ++f) {
    const FloorLevel& l = seg.floors[f];
    insert_floor.Run(
        building, static_cast<int64_t>(f), l.z_floor,
        std::isfinite(l.z_ceiling) ? std::optional<double>(l.z_ceiling) : std::optional<double>());
    floor_ids.push_back(db.LastInsertRowId());
  }
  db.Prepare(sql::kUpdateNumFloors).Run(building, static_cast<int64_t>(seg.floors.size()));

  std::vector<int64_t> room_ids(seg.NumRooms());
  auto floor_id = [&](size_t r) {
    const int f = seg.room_floor[r];
    return f >= 0 ? std::optional<int64_t>(floor_ids[f]) : std::optional<int64_t>();
  };
  if (result.given) {
    db::Statement update = db.Prepare(sql::kUpdateGivenRoom);
    for (size_t r = 0; r < seg.NumRooms(); ++r) {
      const CategoryGuess g = InferSceneCategory(evidence[r]);
      room_ids[r] = given_ids[r];
      update.Run(room_ids[r], floor_id(r), g.category, g.confidence);
    }
  } else {
    db::Statement insert = db.Prepare(sql::kRoomsInsertRoom);
    for (size_t r = 0; r < seg.NumRooms(); ++r) {
      const CategoryGuess g = InferSceneCategory(evidence[r]);
      const edits::CarriedEdit* e = carrier.EditOf(static_cast<int32_t>(r));
      const std::string automatic = "room_" + std::to_string(r + 1);
      const std::string name = e && e->name ? *e->name : automatic;
      if (e && e->scene_category) {
        insert.Run(building, floor_id(r), name, *e->scene_category, std::nullopt, "manual",
                   next_id++);
      } else {
        insert.Run(building, floor_id(r), name, g.category, g.confidence, "inferred", next_id++);
      }
      room_ids[r] = db.LastInsertRowId();
      carrier.Record(static_cast<int32_t>(r), room_ids[r], automatic);
    }
    db::BulkInsert face(db, sql::kUpsertFaceRooms, 2, sql::kUpsertFaceRoomsTail);
    for (size_t f = 0; f < seg.face_room.size(); ++f) {
      if (seg.face_room[f] < 0) continue;
      face.Add(static_cast<int64_t>(f), room_ids[seg.face_room[f]]);
    }
    face.Flush();
  }
  for (int32_t r : seg.face_room) result.faces += r >= 0;
  db::Statement object = db.Prepare(sql::kUpdateObjectRoom);
  for (size_t o = 0; o < objects.ids.size(); ++o) {
    if (objects.room[o] < 0) continue;
    object.Run(objects.ids[o], room_ids[objects.room[o]]);
    ++result.objects_placed;
  }
  db::Statement cams = db.Prepare(sql::kRoomsCameras);
  db::Statement camera = db.Prepare(sql::kRoomsUpdateCameraRoom);
  while (cams.Step()) {
    const int32_t r = seg.RoomAt({cams.Double(1), cams.Double(2), cams.Double(3)});
    if (r < 0) continue;
    camera.Run(cams.Int(0), room_ids[r]);
    ++result.cameras_placed;
  }
  result.merges = carrier.Finish(&room_ids).merges;
  result.floors = seg.floors.size();
  result.rooms = seg.NumRooms() - result.merges;
  scope.Commit(options.ToJson(), static_cast<int64_t>(result.floors + result.rooms + result.faces),
               std::to_string(result.floors) + " floors, " + std::to_string(result.rooms) +
                   " rooms (" + (result.given ? "given with the scan" : "segmented") + ")");
  return result;
}

}  // namespace sg3d
