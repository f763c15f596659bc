// The rooms, attributes and relations stages on a constructed building whose answers are
// known: an L-shaped room and a square room, three boxes, two cameras.
#include <gtest/gtest.h>

#include "attributes/attributes_stage.h"
#include "db/database.h"
#include "edits/edit.h"
#include "db/mesh_store.h"
#include "pipeline/build.h"
#include "relations/relations_stage.h"
#include "rooms/rooms_stage.h"
#include "scan/room_labels.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d {
namespace {

using testing::AddQuad;
using testing::AddWall;
using testing::BoxMesh;
using testing::TempDir;

constexpr double kHeight = 3.2;

using testing::Real;

// L-shaped room: [0,4]×[0,2] ∪ [0,2]×[2,4] (12 m²); square room [5,8]×[0,3] (9 m²).
// Boxes: A 2×1×0.5 "bed" and B 0.5³ "book" in the L, C 0.5×0.5×1 "toilet" in the square
// (all below the wall band, so that none narrows a room). The 1×2×3 box is in shape_test.
class Graph : public ::testing::Test {
 protected:
  void SetUp() override {
    Mesh m;
    AddQuad(&m, {0, 0, 0}, {4, 0, 0}, {0, 2, 0});
    AddQuad(&m, {0, 2, 0}, {2, 0, 0}, {0, 2, 0});
    AddQuad(&m, {0, 0, kHeight}, {0, 2, 0}, {4, 0, 0});
    AddQuad(&m, {0, 2, kHeight}, {0, 2, 0}, {2, 0, 0});
    const double l[][2] = {{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}, {0, 0}};
    for (int i = 0; i < 6; ++i) AddWall(&m, l[i][0], l[i][1], l[i + 1][0], l[i + 1][1], 0, kHeight);
    AddQuad(&m, {5, 0, 0}, {3, 0, 0}, {0, 3, 0});
    AddQuad(&m, {5, 0, kHeight}, {0, 3, 0}, {3, 0, 0});
    const double q[][2] = {{5, 0}, {8, 0}, {8, 3}, {5, 3}, {5, 0}};
    for (int i = 0; i < 4; ++i) AddWall(&m, q[i][0], q[i][1], q[i + 1][0], q[i + 1][1], 0, kHeight);
    const Mesh boxes[] = {BoxMesh({0.55, 0.55, 0.05}, {2.55, 1.55, 0.55}),
                          BoxMesh({3.0, 0.5, 0.0}, {3.5, 1.0, 0.5}),
                          BoxMesh({6.0, 1.0, 0.0}, {6.5, 1.5, 1.0})};
    const char* classes[] = {"bed", "book", "toilet"};
    std::vector<std::pair<size_t, size_t>> ranges;
    for (const Mesh& b : boxes) {
      ranges.emplace_back(m.NumFaces(), m.NumFaces() + b.NumFaces());
      m.Append(b);
    }
    db_ = db::Database::Open(dir_ / "g.db");
    db::Transaction txn(*db_);
    db_->Exec("INSERT INTO building (id, name) VALUES (1, 'constructed')");
    db::WriteMesh(*db_, 1, m, "constructed");
    db_->Exec(
        "INSERT INTO camera (id, building_id, name, projection, width, height, fov_h, fov_v, "
        "px, py, pz, qw, qx, qy, qz) VALUES "
        "(1, 1, 'in_l', 'equirectangular', 64, 32, 360, 180, 1, 3, 1.5, 1, 0, 0, 0), "
        "(2, 1, 'in_square', 'equirectangular', 64, 32, 360, 180, 6.5, 2.5, 1.5, 1, 0, 0, 0)");
    for (int k = 0; k < 3; ++k) {
      db_->Prepare("INSERT INTO object (id, building_id, class, score) VALUES (?1, 1, ?2, 0.9)")
          .Run(k + 1, classes[k]);
      db::Statement f =
          db_->Prepare("INSERT INTO face_segment (face_id, object_id) VALUES (?1, ?2)");
      for (size_t i = ranges[k].first; i < ranges[k].second; ++i)
        f.Run(static_cast<int64_t>(i), k + 1);
    }
    txn.Commit();
    mesh_ = m;
  }
  void RunAll() {
    RunStage(*db_, "rooms", &RunRooms, RoomsOptions{});
    RunStage(*db_, "attributes", &RunAttributes, AttributesOptions{});
    RunStage(*db_, "relations", &RunRelations, RelationsOptions{});
  }
  double Q(const std::string& sql) { return Real(*db_, sql); }
  TempDir dir_;
  std::unique_ptr<db::Database> db_;
  Mesh mesh_;
};

TEST_F(Graph, RoomsParentsAndCategories) {
  const RoomsResult r = RunStage(*db_, "rooms", &RunRooms, RoomsOptions{});
  EXPECT_EQ(r.floors, 1u);
  ASSERT_EQ(r.rooms, 2u);
  EXPECT_FALSE(r.given);
  EXPECT_EQ(Q("SELECT num_floors FROM building"), 1);
  EXPECT_NEAR(Q("SELECT z_floor FROM floor"), 0.0, 1e-6);
  EXPECT_NEAR(Q("SELECT z_ceiling FROM floor"), kHeight, 1e-6);
  // Parent spaces: A and B share the L, C and the second camera the square.
  EXPECT_EQ(Q("SELECT count(DISTINCT room_id) FROM object WHERE id IN (1, 2)"), 1);
  EXPECT_NE(Q("SELECT room_id FROM object WHERE id = 1"),
            Q("SELECT room_id FROM object WHERE id = 3"));
  EXPECT_EQ(Q("SELECT room_id FROM camera WHERE id = 1"),
            Q("SELECT room_id FROM object WHERE id = 1"));
  EXPECT_EQ(Q("SELECT room_id FROM camera WHERE id = 2"),
            Q("SELECT room_id FROM object WHERE id = 3"));
  // Categories from the objects, with a confidence, recorded as inferred.
  EXPECT_EQ(Q("SELECT count(*) FROM room r JOIN object o ON o.room_id = r.id "
              "WHERE o.id = 1 AND r.scene_category = 'bedroom'"),
            1);
  EXPECT_EQ(Q("SELECT count(*) FROM room r JOIN object o ON o.room_id = r.id "
              "WHERE o.id = 3 AND r.scene_category = 'bathroom'"),
            1);
  EXPECT_EQ(Q("SELECT count(*) FROM room WHERE scene_category_source = 'inferred' "
              "AND scene_category_confidence > 0 AND floor_id IS NOT NULL"),
            2);
  // Every face of the building has a room.
  EXPECT_EQ(Q("SELECT count(*) FROM face_segment WHERE room_id IS NOT NULL"), mesh_.NumFaces());
  EXPECT_EQ(Q("SELECT count(*) FROM manual_change"), 0);
}

TEST_F(Graph, AttributesOfBoxesRoomsAndBuilding) {
  RunAll();
  // Box A, 2 × 1 × 0.5 m.
  EXPECT_NEAR(Q("SELECT volume FROM object WHERE id = 1"), 1.0, 1e-4);
  EXPECT_NEAR(Q("SELECT floor_area FROM object WHERE id = 1"), 2.0, 1e-4);
  EXPECT_NEAR(Q("SELECT surface_area FROM object WHERE id = 1"), 7.0, 1e-4);
  EXPECT_NEAR(Q("SELECT size_x FROM object WHERE id = 1"), 2.0, 1e-5);
  EXPECT_NEAR(Q("SELECT size_y FROM object WHERE id = 1"), 1.0, 1e-5);
  EXPECT_NEAR(Q("SELECT size_z FROM object WHERE id = 1"), 0.5, 1e-5);
  EXPECT_NEAR(Q("SELECT location_z FROM object WHERE id = 1"), 0.3, 1e-5);
  EXPECT_NEAR(Q("SELECT obb_size_x * obb_size_y * obb_size_z FROM object WHERE id = 1"), 1.0, 1e-4);
  // Faces at voxel centres: x 5…25, y 5…15, z 0…5, less the inside.
  EXPECT_EQ(Q("SELECT voxel_count FROM object WHERE id = 1"), 21 * 11 * 6 - 19 * 9 * 4);
  EXPECT_EQ(Q("SELECT count(*) FROM voxel WHERE node_type = 'object' AND node_id = 1"),
            21 * 11 * 6 - 19 * 9 * 4);
  EXPECT_EQ(Q("SELECT min(i) FROM voxel WHERE node_type = 'object' AND node_id = 1"), 5);
  EXPECT_EQ(Q("SELECT voxel_size FROM voxel_grid"), 0.1);
  EXPECT_NEAR(Q("SELECT volume FROM object WHERE id = 2"), 0.125, 1e-5);
  // The L-shaped room: 12 m² of floor, not its 16 m² bounding box nor its hull.
  const std::string l = "(SELECT room_id FROM object WHERE id = 1)";
  EXPECT_NEAR(Q("SELECT floor_area FROM room WHERE id = " + l), 12.0, 1e-4);
  EXPECT_NEAR(Q("SELECT volume FROM room WHERE id = " + l), 12.0 * kHeight, 1e-3);
  EXPECT_NEAR(Q("SELECT size_x FROM room WHERE id = " + l), 4.0, 1e-5);
  EXPECT_GT(Q("SELECT voxel_count FROM room WHERE id = " + l), 0);
  EXPECT_NEAR(Q("SELECT floor_area FROM room WHERE id != " + l), 9.0, 1e-4);
  // Building: the floors of its rooms, its box, a bedroom makes it residential.
  EXPECT_NEAR(Q("SELECT floor_area FROM building"), 21.0, 1e-4);
  EXPECT_NEAR(Q("SELECT size_x FROM building"), 8.0, 1e-5);
  EXPECT_NEAR(Q("SELECT size_z FROM building"), kHeight, 1e-5);
  EXPECT_NEAR(Q("SELECT volume FROM building"), 29 * kHeight,
              1e-3);  // hull: (0,0) (8,0) (8,3) (2,4) (0,4)
  EXPECT_EQ(Q("SELECT count(*) FROM building WHERE function = 'residential'"), 1);
  // Affordances come from the per-class table.
  EXPECT_EQ(
      Q("SELECT count(*) FROM object_affordance WHERE object_id = 1 AND affordance = 'sleep on'"),
      1);
}

TEST_F(Graph, PairsAndTheirViews) {
  RunAll();
  EXPECT_EQ(Q("SELECT count(*) FROM object_pair"), 3);
  EXPECT_EQ(Q("SELECT count(*) FROM room_pair"), 1);
  // Same parent room: only A and B, both directions in the view.
  EXPECT_EQ(Q("SELECT count(*) FROM object_pair WHERE same_room_id IS NOT NULL"), 1);
  EXPECT_EQ(Q("SELECT count(*) FROM same_parent_room"), 2);
  EXPECT_EQ(Q("SELECT other_id FROM same_parent_room WHERE object_id = 2"), 1);
  // Relative magnitude: A is 8 times B's volume, 4 times its x size.
  EXPECT_NEAR(Q("SELECT volume_ratio FROM object_pair WHERE object_a = 1 AND object_b = 2"), 8.0,
              1e-3);
  EXPECT_NEAR(Q("SELECT volume_ratio FROM relative_magnitude WHERE object_id = 2 AND other_id = 1"),
              1.0 / 8, 1e-6);
  EXPECT_NEAR(Q("SELECT size_x_ratio FROM object_pair WHERE object_a = 1 AND object_b = 2"), 4.0,
              1e-4);
  EXPECT_EQ(Q("SELECT count(*) FROM relative_magnitude WHERE object_id = 1 AND other_id = 2 "
              "AND relation = 'larger'"),
            1);
  EXPECT_EQ(Q("SELECT count(*) FROM relative_magnitude WHERE object_id = 2 AND other_id = 1 "
              "AND relation = 'smaller'"),
            1);
  EXPECT_NEAR(
      Q("SELECT floor_area_ratio FROM room_relative_magnitude r JOIN room a ON a.id = r.room_id "
        "WHERE a.floor_area > 10"),
      12.0 / 9.0, 1e-4);
  // Surface distances: A–B 0.45 m along x; B–C from B's corner (3.5, 1, 0.5) to C's face x=6.
  EXPECT_NEAR(Q("SELECT surface_distance FROM object_pair WHERE object_a = 1 AND object_b = 2"),
              0.45, 1e-4);
  EXPECT_NEAR(Q("SELECT surface_distance FROM object_pair WHERE object_a = 2 AND object_b = 3"),
              2.5, 1e-4);
}

// Support, containment and the boxes, on pieces whose answers are known: a cup 1 cm above a
// table top, a bowl in a closed cabinet, a chair beside the table and a plate on the floor
// beside the cabinet, touching both of them (on nothing: the floor is no object).
TEST(Relations, OnInsideAndBoxes) {
  TempDir dir;
  auto db = db::Database::Open(dir / "r.db");
  Mesh m;
  const Mesh pieces[] = {BoxMesh({0, 0, 0}, {2, 1, 0.75}),           // 1 table
                         BoxMesh({0.5, 0.4, 0.76}, {0.6, 0.5, 0.86}),  // 2 cup, 1 cm up
                         BoxMesh({3, 0, 0}, {4, 1, 1}),              // 3 cabinet
                         BoxMesh({3.3, 0.3, 0.2}, {3.5, 0.5, 0.3}),    // 4 bowl, inside
                         BoxMesh({0, 1.5, 0}, {0.5, 2, 0.9}),        // 5 chair
                         BoxMesh({2, 0, 0}, {3, 0.3, 0.02})};        // 6 plate on the floor
  const char* classes[] = {"dining table", "cup", "refrigerator", "bowl", "chair", "bowl"};
  db::Transaction txn(*db);
  db->Exec("INSERT INTO building (id, name) VALUES (1, 'pieces')");
  for (int k = 0; k < 6; ++k) {
    const size_t first = m.NumFaces();
    m.Append(pieces[k]);
    db->Prepare("INSERT INTO object (id, building_id, class) VALUES (?1, 1, ?2)")
        .Run(k + 1, classes[k]);
    for (size_t f = first; f < m.NumFaces(); ++f) {
      db->Prepare("INSERT INTO face_segment (face_id, object_id) VALUES (?1, ?2)")
          .Run(static_cast<int64_t>(f), k + 1);
    }
  }
  db::WriteMesh(*db, 1, m, "pieces");
  txn.Commit();
  const RelationsResult r = RunStage(*db, "relations", &RunRelations, RelationsOptions{});
  EXPECT_EQ(r.supports, 1u);
  EXPECT_EQ(r.containments, 1u);
  auto text = [&](const std::string& sql) {
    db::Statement s = db->Prepare(sql);
    std::string out;
    while (s.Step()) out += (out.empty() ? "" : ";") + s.Text(0);
    return out;
  };
  EXPECT_EQ(text("SELECT subject || ' ' || predicate || ' ' || object FROM object_predicate "
                 "WHERE predicate IN ('on', 'supports', 'inside', 'contains') "
                 "ORDER BY subject, object"),
            "1 supports 2;2 on 1;3 contains 4;4 inside 3");
  EXPECT_NEAR(Real(*db, "SELECT value FROM object_predicate WHERE predicate = 'on'"), 0.01, 1e-6);
  EXPECT_EQ(Real(*db, "SELECT on_object + 2 * inside FROM object_relation WHERE subject = 2 AND "
                      "object = 1"),
            1);
  EXPECT_EQ(Real(*db, "SELECT supports + 2 * contains FROM object_relation WHERE subject = 3 AND "
                      "object = 4"),
            2);
  // The R*Tree: every piece's box (32-bit floats, rounded outward), and a box query.
  EXPECT_EQ(Real(*db, "SELECT count(*) FROM object_box"), 6);
  EXPECT_NEAR(Real(*db, "SELECT max_z FROM object_box WHERE id = 1"), 0.75, 1e-6);
  EXPECT_EQ(text("SELECT id FROM object_box WHERE max_x >= 2.9 AND min_x <= 3.6 AND max_y >= 0 "
                 "AND min_y <= 1 AND min_z <= 0.5 ORDER BY id"),
            "3;4;6");
  // Options out of range are refused by name, before anything is written.
  RelationsOptions bad;
  bad.support_overlap = 2;
  EXPECT_NE(testing::ErrorOf([&] { RunStage(*db, "relations", &RunRelations, bad); })
                .find("support_overlap"),
            std::string::npos);
  EXPECT_EQ(Real(*db, "SELECT count(*) FROM object_box"), 6);
}

TEST_F(Graph, ManualChangesAreRecordedAndSurviveStages) {
  RunAll();
  const int64_t room = static_cast<int64_t>(Q("SELECT room_id FROM object WHERE id = 1"));
  // By SQL: recorded, and the category's source becomes manual.
  db_->Prepare("UPDATE room SET scene_category = 'kitchen' WHERE id = ?1").Run(room);
  EXPECT_EQ(Q("SELECT count(*) FROM manual_change WHERE table_name = 'room' AND column = "
              "'scene_category' AND old_value = 'bedroom' AND new_value = 'kitchen'"),
            1);
  EXPECT_EQ(Q("SELECT count(*) FROM room WHERE scene_category_source = 'manual' AND "
              "scene_category_confidence IS NULL"),
            1);
  // Through the edit API, signed; a value outside the vocabulary changes nothing.
  edits::ApplyEdit(*db_, {"object", 2, "material", "paper", false, "tester"});
  EXPECT_EQ(
      Q("SELECT count(*) FROM manual_change WHERE column = 'material' AND changed_by = 'tester'"),
      1);
  try {
    edits::ApplyEdit(*db_, {"object", 2, "material", "papyrus", false, "tester"});
    ADD_FAILURE() << "accepted a material outside the vocabulary";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'papyrus' is not a material"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("polished stone"), std::string::npos) << e.what();
  }
  EXPECT_THROW(edits::ApplyEdit(*db_, {"object", 99, "material", "paper", false, ""}), Error);
  EXPECT_THROW(edits::ApplyEdit(*db_, {"room", room, "volume", "3", false, ""}), Error);
  edits::ApplyEdit(*db_, {"camera", 1, "lens", "fisheye", true, ""});
  EXPECT_EQ(Q("SELECT count(*) FROM attribute WHERE node_type = 'camera' AND key = 'lens'"), 1);
  EXPECT_EQ(Q("SELECT count(*) FROM manual_change"), 2);
  // A person's function survives the attributes stage; stages record no manual changes.
  edits::ApplyEdit(*db_, {"building", 1, "function", "office", false, ""});
  RunStage(*db_, "attributes", &RunAttributes, AttributesOptions{});
  EXPECT_EQ(Q("SELECT count(*) FROM building WHERE function = 'office'"), 1);
  const double old_max = Q("SELECT max(id) FROM room");
  RunStage(*db_, "rooms", &RunRooms, RoomsOptions{});
  EXPECT_EQ(Q("SELECT count(*) FROM manual_change"), 3);
  // The new rooms are numbered above the old, so no old room's history names one of them.
  EXPECT_GT(Q("SELECT min(id) FROM room"), old_max);
  EXPECT_EQ(Q("SELECT count(*) FROM stage_writing"), 0);
  EXPECT_EQ(Q("SELECT count(*) FROM object WHERE id = 2 AND material = 'paper'"), 1);
  // The category set by hand carried over to the rerun's room that is the same space.
  EXPECT_EQ(Q("SELECT count(*) FROM room r JOIN object o ON o.room_id = r.id WHERE o.id = 1 "
              "AND r.scene_category = 'kitchen' AND r.scene_category_source = 'manual'"),
            1);
  EXPECT_EQ(Q("SELECT count(*) FROM room WHERE scene_category_source = 'manual'"), 1);
}

TEST_F(Graph, RoomsGivenWithTheScanAreKept) {
  // Two given rooms split at y = 2: the L's lower leg is one, the rest the other.
  db_->Exec(
      "INSERT INTO room (id, building_id, name, source) VALUES (10, 1, 'south', 'scan'), "
      "(11, 1, 'north', 'scan')");
  {
    db::Transaction txn(*db_);
    db::Statement f = db_->Prepare(
        "INSERT INTO face_segment (face_id, room_id) VALUES (?1, ?2) "
        "ON CONFLICT (face_id) DO UPDATE SET room_id = excluded.room_id");
    for (size_t i = 0; i < mesh_.NumFaces(); ++i) {
      f.Run(static_cast<int64_t>(i), mesh_.FaceCentroid(i).y() < 2 ? 10 : 11);
    }
    txn.Commit();
  }
  const RoomsResult r = RunStage(*db_, "rooms", &RunRooms, RoomsOptions{});
  EXPECT_TRUE(r.given);
  EXPECT_EQ(r.rooms, 2u);
  EXPECT_EQ(Q("SELECT count(*) FROM room"), 2);
  EXPECT_EQ(Q("SELECT count(*) FROM room WHERE source = 'scan' AND floor_id IS NOT NULL"), 2);
  EXPECT_EQ(Q("SELECT room_id FROM camera WHERE id = 1"), 11);  // at y = 3
  // A rerun keeps them too.
  RunStage(*db_, "rooms", &RunRooms, RoomsOptions{});
  EXPECT_EQ(Q("SELECT count(*) FROM room WHERE source = 'scan'"), 2);
}

TEST_F(Graph, BadOptionsWriteNothing) {
  RunAll();
  const double voxels = Q("SELECT count(*) FROM voxel");
  AttributesOptions bad;
  bad.voxel_size = 0;
  EXPECT_THROW(RunStage(*db_, "attributes", &RunAttributes, AttributesOptions(bad)), Error);
  EXPECT_EQ(Q("SELECT count(*) FROM voxel"), voxels);
  EXPECT_EQ(Q("SELECT count(*) FROM stage_run WHERE stage = 'attributes'"), 1);
  RoomsOptions rooms;
  rooms.segment.cell = -1;
  EXPECT_THROW(RunStage(*db_, "rooms", &RunRooms, RoomsOptions(rooms)), Error);
  EXPECT_EQ(Q("SELECT count(*) FROM room"), 2);
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// Dense pair tables grow as n²: past the limit the stage refuses before writing a row.
TEST(Limits, PairTablesAreBoundedAndRoomLabelsToo) {
  testing::TempDir dir;
  auto db = db::Database::Open(dir / "many.db");
  db->Exec("INSERT INTO building (id, name) VALUES (1, 'b')");
  db->Exec(
      "WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < 6400) "
      "INSERT INTO object (building_id, class) SELECT 1, 'chair' FROM n");
  RelationsOptions o;
  o.surface_distance = false;
  const std::string e = testing::ErrorOf([&] { RunStage(*db, "relations", &RunRelations, o); });
  EXPECT_NE(e.find("6400 objects make 20476800 object_pair rows, over the limit of 20000000"),
            std::string::npos)
      << e;
  EXPECT_EQ(testing::Int(*db, "SELECT count(*) FROM stage_run"), 0);
  // One label per face is not a room each.
  std::string labels;
  for (int f = 0; f < 6000; ++f) labels += "room_" + std::to_string(f) + "\n";
  testing::WriteFile(dir / "rooms.txt", labels);
  const std::string r = testing::ErrorOf([&] { ReadRoomLabels(dir / "rooms.txt", 6000); });
  EXPECT_NE(r.find("rooms.txt: line 5001: more than 5000 distinct room labels"), std::string::npos)
      << r;
}

}  // namespace
}  // namespace sg3d
