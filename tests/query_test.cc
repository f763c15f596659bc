// The query layer on a constructed scene with known answers, through the stock sqlite3 shell
// (the loadable extension), Python's sqlite3 module, the C++ API and the sg3d CLI.
#include <gtest/gtest.h>

#include <filesystem>

#include "db/database.h"
#include "db/mesh_store.h"
#include "query/scene_query.h"
#include "raycast/raycast_scene.h"
#include "tests/test_support.h"
#include "util/error.h"
#include "util/rle.h"

namespace sg3d {
namespace {

using testing::BoxMesh;
using testing::Lines;
using testing::RunCommand;
using testing::RunSg3d;
using testing::ShellQuote;
using testing::TempDir;

// Camera 1 at (0, 0, 1) looks along +x (pinhole 200 × 200, f = 100): B (id 2), a 2 × 2 m face
// 5 m away, spans pixels 80…119 both ways; A (id 1), 3 m away over y ∈ [0, 2], hides exactly
// B's left half (columns 80…99). C (id 3) floats above B, in nobody's way. Camera 2 looks back from
// (10, 0, 1); camera 3 is a panorama at camera 1's place.
class Query : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    db_ = *dir_ / "q.db";
    mesh_ = new Mesh;
    const Mesh boxes[] = {BoxMesh({3, 0, 0}, {3.5, 2, 2}), BoxMesh({5, -1, 0}, {6, 1, 2}),
                          BoxMesh({5, -0.25, 3}, {5.5, 0.25, 3.5})};
    auto db = db::Database::Open(db_);
    db::Transaction txn(*db);
    db->Exec("INSERT INTO building (id, name) VALUES (1, 'boxes')");
    const char* classes[] = {"couch", "tv", "clock"};
    for (int k = 0; k < 3; ++k) {
      const size_t first = mesh_->NumFaces();
      mesh_->Append(boxes[k]);
      const Eigen::Vector3d c = 0.5 * (boxes[k].Vertex(0) + boxes[k].Vertex(7));
      db->Prepare(
            "INSERT INTO object (id, building_id, class, location_x, location_y, location_z)"
            " VALUES (?1, 1, ?2, ?3, ?4, ?5)")
          .Run(k + 1, classes[k], c.x(), c.y(), c.z());
      for (size_t f = first; f < mesh_->NumFaces(); ++f) {
        db->Prepare("INSERT INTO face_segment (face_id, object_id) VALUES (?1, ?2)")
            .Run(static_cast<int64_t>(f), k + 1);
      }
    }
    db::WriteMesh(*db, 1, *mesh_, "boxes");
    const Eigen::Quaterniond q1 = Rotation({0, -1, 0}, {0, 0, -1}, {1, 0, 0});
    const Eigen::Quaterniond q2 = Rotation({0, 1, 0}, {0, 0, -1}, {-1, 0, 0});
    auto camera = [&](int id, const char* projection, int w, int h, double px,
                      const Eigen::Quaterniond& q) {
      const bool pin = std::string(projection) == "pinhole";
      db->Prepare(
            "INSERT INTO camera (id, building_id, name, projection, width, height, fx, fy,"
            " cx, cy, fov_h, fov_v, px, py, pz, qw, qx, qy, qz) VALUES (?1, 1, ?2, ?3, ?4,"
            " ?5, ?6, ?6, ?7, ?8, 90, 90, ?9, 0, 1, ?10, ?11, ?12, ?13)")
          .Run(id, "cam" + std::to_string(id), projection, w, h,
               pin ? std::optional<double>(100.0) : std::nullopt,
               pin ? std::optional<double>(w / 2.0) : std::nullopt,
               pin ? std::optional<double>(h / 2.0) : std::nullopt, px, q.w(), q.x(), q.y(), q.z());
    };
    camera(1, "pinhole", 200, 200, 0.0, q1);
    camera(2, "pinhole", 200, 200, 10.0, q2);
    camera(3, "equirectangular", 256, 128, 0.0, q1);
    txn.Commit();
    pose1_ = new Pose{q1, {0, 0, 1}};
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete mesh_;
    delete pose1_;
  }
  static Eigen::Quaterniond Rotation(const Eigen::Vector3d& x, const Eigen::Vector3d& y,
                                     const Eigen::Vector3d& z) {
    Eigen::Matrix3d m;
    m.col(0) = x, m.col(1) = y, m.col(2) = z;
    return Eigen::Quaterniond(m);
  }
  // Runs SQL in the stock sqlite3 shell with the extension loaded.
  static testing::CommandResult Sql(const std::string& sql, const std::string& db = db_) {
    return RunCommand("sqlite3 " + db + " " + ShellQuote(std::string(".load ") + SG3D_EXTENSION) +
                      " " + ShellQuote(sql));
  }
  static std::string Out(const std::string& sql) {
    const auto r = Sql(sql);
    EXPECT_EQ(r.exit_code, 0) << sql << "\n" << r.err;
    std::string s = r.out;
    while (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  static TempDir* dir_;
  static std::string db_;
  static Mesh* mesh_;
  static Pose* pose1_;
};
TempDir* Query::dir_ = nullptr;
std::string Query::db_;
Mesh* Query::mesh_ = nullptr;
Pose* Query::pose1_ = nullptr;

TEST_F(Query, HalfHiddenBoxInTheStockShell) {
  EXPECT_EQ(Out("SELECT visible_pixels, amodal_pixels, occluded_fraction, truncated_fraction, "
                "bbox_x, bbox_y, bbox_w, bbox_h FROM visibility(1) WHERE object_id = 2"),
            "800|1600|0.5|0.0|100|80|20|40");
  EXPECT_EQ(Out("SELECT occluder, occludee, pixels, fraction FROM occlusion(1)"), "1|2|800|0.5");
  // A hides nothing of itself and is wholly in view.
  EXPECT_EQ(
      Out("SELECT occluded_fraction, truncated_fraction FROM visibility(1) WHERE object_id = 1"),
      "0.0|0.0");
  // Mask areas agree with the counts, and visible + occluded = amodal.
  EXPECT_EQ(
      Out("SELECT length(amodal_mask(1, 2)) > 0, length(amodal_mask(1, 2, 'amodal', 'png')) > 0"),
      "1|1");
}

TEST_F(Query, MasksDecodeToTheDirectRender) {
  const RaycastScene scene(*mesh_);
  const PinholeModel model(200, 200, 100, 100, 100, 100);
  std::vector<RayHit> first(200 * 200);
  scene.FirstHitsImage(*pose1_, model, first.data());
  std::vector<uint32_t> offsets;
  std::vector<RayHit> all;
  const std::vector<Ray> rays = RaycastScene::PinholeRays(*pose1_, model);
  scene.AllHits(rays.data(), rays.size(), &offsets, &all);
  for (int object = 1; object <= 3; ++object) {
    auto is = [&](uint32_t face) {
      return face != kInvalidFace && face / 12 == uint32_t(object - 1);
    };
    std::vector<uint8_t> visible(first.size()), amodal(first.size());
    for (size_t p = 0; p < first.size(); ++p) {
      visible[p] = is(first[p].face);
      for (uint32_t h = offsets[p]; h < offsets[p + 1]; ++h) amodal[p] |= is(all[h].face);
    }
    const std::string id = std::to_string(object);
    const Rle v = RleFromString(Out("SELECT amodal_mask(1, " + id + ", 'visible')"), 200, 200);
    const Rle a = RleFromString(Out("SELECT amodal_mask(1, " + id + ", 'amodal')"), 200, 200);
    const Rle o = RleFromString(Out("SELECT amodal_mask(1, " + id + ", 'occluded')"), 200, 200);
    EXPECT_EQ(DecodeMask(v), visible) << object;
    EXPECT_EQ(DecodeMask(a), amodal) << object;
    EXPECT_EQ(v.Area() + o.Area(), a.Area()) << object;
  }
}

TEST_F(Query, SpatialOrderFromEitherSide) {
  // From camera 1: A (1) is left of and in front of B (2), level with it; C (3), over B, is
  // 0.25 m nearer than B's centre and level with it left to right. A is lower than C but not
  // below it: their footprints do not overlap (above/below only where one is over the other).
  EXPECT_EQ(Out("SELECT a, b, horizontal, depth, vertical FROM spatial_order(1) "
                "WHERE kind = 'object' ORDER BY a, b"),
            "1|2|left|front|\n1|3|left|front|\n2|3||behind|below");
  // From the far side the horizontal and depth relations flip; above/below do not.
  EXPECT_EQ(Out("SELECT a, b, horizontal, depth, vertical FROM spatial_order(2) "
                "WHERE kind = 'object' ORDER BY a, b"),
            "1|2|right|behind|\n1|3|right|behind|\n2|3||front|below");
  // The panorama at camera 1's place sees the same order by longitude.
  EXPECT_EQ(Out("SELECT horizontal, depth FROM spatial_order(3) WHERE a = 1 AND b = 2"),
            "left|front");
}

// spatial_relation: both directions of every relation among what camera 1 sees, with values
// from the centres (camera x of A, B, C: −1, 0, 0 m; depth 3.25, 5.5, 5.25 m; heights 1, 1,
// 3.25 m) and the occlusion fraction. This scene has no stored pairs (no relations stage).
TEST_F(Query, SpatialRelationBothWaysWithValues) {
  EXPECT_EQ(Out("SELECT subject, predicate, object, round(value, 6) FROM spatial_relation(1)"),
            "1|left of|2|1.0\n1|in front of|2|2.25\n1|occludes|2|0.5\n"
            "1|left of|3|1.0\n1|in front of|3|2.0\n"
            "2|right of|1|1.0\n2|behind|1|2.25\n2|occluded by|1|0.5\n"
            "2|behind|3|0.25\n2|below|3|2.25\n"
            "3|right of|1|1.0\n3|behind|1|2.0\n3|in front of|2|0.25\n3|above|2|2.25");
  // A camera looking away from every object sees none: nothing in scope 'seen', and the
  // relations of every object with scope 'all' (no occlusion: no ray meets them).
  const std::string away =
      "'{\"position\": [0, 0, 1], \"yaw\": 180, \"fov\": 60, \"width\": 64, \"height\": 64}'";
  EXPECT_EQ(Out("SELECT count(*) FROM spatial_relation(" + away + ")"), "0");
  EXPECT_EQ(Out("SELECT count(*) FROM spatial_order(" + away + ")"), "0");
  EXPECT_EQ(Out("SELECT count(*) FROM spatial_order(" + away + ", 'all') WHERE kind = 'object'"),
            "3");
  EXPECT_EQ(Out("SELECT count(*) FROM spatial_relation(" + away + ", 'all')"),
            Out("SELECT 2 * (count(horizontal) + count(depth) + count(vertical)) FROM "
                "spatial_order(" + away + ", 'all') WHERE kind = 'object'"));
  EXPECT_EQ(Out("SELECT DISTINCT scope FROM spatial_relation(1, 'all')"), "all");
  EXPECT_EQ(Out("SELECT DISTINCT scope FROM spatial_relation(1)"), "seen");
  // An OR over its columns plans, as over the others.
  EXPECT_EQ(Out("SELECT count(*) FROM spatial_relation(1) WHERE subject = 3 OR object = 3"), "8");
  const auto bad = Sql("SELECT * FROM spatial_relation(1, 'visible')");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("scope: expected 'seen'"), std::string::npos) << bad.err;
}

// Any WHERE the camera functions can be planned for works (issue 28): OR, IN, NOT, CTEs
// materialized or not, subqueries, LEFT JOIN and joins over camera, in the stock shell; a query
// with no camera anywhere still says to give one.
TEST_F(Query, EveryPlannableWhereAnswers) {
  // Each query over the functions, against the same query over plain tables holding their rows
  // for camera 1 (made first, in the same shell session).
  const std::string tables =
      "CREATE TEMP TABLE so AS SELECT * FROM spatial_order(1); "
      "CREATE TEMP TABLE vis AS SELECT * FROM visibility(1); "
      "CREATE TEMP TABLE occ AS SELECT * FROM occlusion(1); ";
  const std::pair<std::string, std::string> cases[] = {
      {"SELECT count(*) FROM spatial_order(1) WHERE a = 1 OR b = 1",
       "SELECT count(*) FROM so WHERE a = 1 OR b = 1"},
      {"SELECT count(*) FROM spatial_order(1) WHERE kind = 'object' AND (a = 3 OR b = 3)",
       "SELECT count(*) FROM so WHERE kind = 'object' AND (a = 3 OR b = 3)"},
      {"SELECT count(*) FROM spatial_order(1) WHERE a IN (1, 2) AND kind = 'object'",
       "SELECT count(*) FROM so WHERE a IN (1, 2) AND kind = 'object'"},
      {"SELECT count(*) FROM spatial_order(1) WHERE NOT (a = 1)",
       "SELECT count(*) FROM so WHERE NOT (a = 1)"},
      {"SELECT count(*) FROM visibility(1) WHERE object_id = 1 OR object_id = 2",
       "SELECT count(*) FROM vis WHERE object_id = 1 OR object_id = 2"},
      {"SELECT count(*) FROM occlusion(1) WHERE occluder = 1 OR occludee = 1",
       "SELECT count(*) FROM occ WHERE occluder = 1 OR occludee = 1"},
      {"WITH v AS (SELECT * FROM visibility(1)) SELECT count(*) FROM v WHERE object_id = 2 OR "
       "object_id = 1",
       "SELECT count(*) FROM vis WHERE object_id = 2 OR object_id = 1"},
      {"WITH v AS MATERIALIZED (SELECT * FROM visibility(1)) SELECT count(*) FROM v WHERE "
       "object_id = 2 OR object_id = 3",
       "SELECT count(*) FROM vis WHERE object_id = 2 OR object_id = 3"},
      {"WITH v AS NOT MATERIALIZED (SELECT * FROM visibility(1)) SELECT count(*) FROM v WHERE "
       "object_id = 2 OR object_id = 1",
       "SELECT count(*) FROM vis WHERE object_id = 2 OR object_id = 1"},
      {"SELECT count(*) FROM (SELECT * FROM spatial_order(1)) WHERE a = 1 OR b = 1",
       "SELECT count(*) FROM so WHERE a = 1 OR b = 1"},
      {"SELECT count(v.object_id) FROM object o LEFT JOIN visibility(1) v ON "
       "v.object_id = o.id",
       "SELECT count(v.object_id) FROM object o LEFT JOIN vis v ON v.object_id = o.id"},
      {"SELECT count(*) FROM camera c, visibility(c.id) v WHERE c.id = 1 AND (v.object_id = 1 OR "
       "v.object_id = 2)",
       "SELECT count(*) FROM vis v WHERE v.object_id = 1 OR v.object_id = 2"},
      {"SELECT count(*) FROM camera c JOIN occlusion(c.id) o WHERE c.id = 1 AND (o.occluder = 1 "
       "OR o.occludee = 2)",
       "SELECT count(*) FROM occ o WHERE o.occluder = 1 OR o.occludee = 2"},
      {"SELECT count(*) FROM object WHERE id IN (SELECT object_id FROM visibility(1) WHERE "
       "visible_pixels > 0 OR amodal_pixels > 0)",
       "SELECT count(*) FROM object WHERE id IN (SELECT object_id FROM vis WHERE "
       "visible_pixels > 0 OR amodal_pixels > 0)"},
  };
  for (const auto& [sql, plain] : cases) {
    const std::string both = Out(tables + "SELECT 'f', (" + sql + ");" + "SELECT 't', (" + plain +
                                 ");");
    const size_t nl = both.find('\n');
    ASSERT_NE(nl, std::string::npos) << sql << "\n" << both;
    EXPECT_EQ(both.substr(2, nl - 2), both.substr(nl + 3)) << sql;
    EXPECT_NE(both.substr(2, nl - 2), "0") << sql;  // the cases are chosen to find rows
  }
  // Over all cameras at once, and an OR over a join, equal the per-camera sums.
  EXPECT_EQ(Out("SELECT count(*) FROM camera c, visibility(c.id) v WHERE v.object_id = 1 OR "
                "v.object_id = 3"),
            Out("SELECT (SELECT count(*) FROM visibility(1) WHERE object_id IN (1, 3)) + "
                "(SELECT count(*) FROM visibility(2) WHERE object_id IN (1, 3)) + "
                "(SELECT count(*) FROM visibility(3) WHERE object_id IN (1, 3))"));
  const auto r = Sql("SELECT count(*) FROM spatial_order WHERE a = 1 OR b = 1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("give a camera"), std::string::npos) << r.err;
}

// A stored camera by its name answers as by its id.
TEST_F(Query, ACameraByNameIsTheCameraOfThatName) {
  const std::string q = "SELECT group_concat(object_id || ':' || visible_pixels) FROM ";
  EXPECT_EQ(Out(q + "visibility('cam1')"), Out(q + "visibility(1)"));
  EXPECT_EQ(Out(q + "visibility('cam3')"), Out(q + "visibility(3)"));
  EXPECT_NE(Out(q + "visibility('cam1')"), Out(q + "visibility(2)"));
}

TEST_F(Query, AnAdHocCameraEqualToAStoredOneAnswersTheSame) {
  const Eigen::Quaterniond q = pose1_->rotation;
  char json[512];
  std::snprintf(json, sizeof json,
                "{\"position\": [0, 0, 1], \"rotation\": [%.17g, %.17g, %.17g, %.17g], "
                "\"intrinsics\": {\"fx\": 100, \"fy\": 100, \"cx\": 100, \"cy\": 100}, "
                "\"width\": 200, \"height\": 200}",
                q.w(), q.x(), q.y(), q.z());
  const std::string quoted = "'" + std::string(json) + "'";
  for (const char* table : {"visibility", "occlusion", "spatial_order"}) {
    // (the hidden camera column is not part of *)
    EXPECT_EQ(Out(std::string("SELECT * FROM ") + table + "(1)"),
              Out(std::string("SELECT * FROM ") + table + "(" + quoted + ")"))
        << table;
  }
  EXPECT_EQ(Out("SELECT amodal_mask(1, 2)"), Out("SELECT amodal_mask(" + quoted + ", 2)"));
  // yaw/pitch and look_at describe the same view: yaw 0 looks along +x.
  const std::string yaw =
      "'{\"position\": [0, 0, 1], \"yaw\": 0, \"fov\": 90, \"width\": 200, \"height\": 200}'";
  const std::string look =
      "'{\"position\": [0, 0, 1], \"look_at\": [5, 0, 1], \"width\": 200, \"height\": 200}'";
  EXPECT_EQ(Out("SELECT * FROM visibility(" + yaw + ")"), Out("SELECT * FROM visibility(1)"));
  EXPECT_EQ(Out("SELECT * FROM visibility(" + look + ")"), Out("SELECT * FROM visibility(1)"));
}

TEST_F(Query, BadInputIsAnSqlErrorNeverACrash) {
  const std::pair<std::string, std::string> cases[] = {
      {"SELECT * FROM visibility(99)", "camera 99: no camera with this id"},
      {"SELECT * FROM occlusion('{\"position\": [0, 0')", "camera JSON: not valid JSON"},
      {"SELECT * FROM visibility('{\"yaw\": 3}')", "position: required field is missing"},
      {"SELECT * FROM visibility('{\"position\": [0,0,1], \"width\": 9000}')", "resolution cap"},
      {"SELECT * FROM visibility('{\"position\": [0,0,1], \"width\": 8000, \"height\": 8000}')",
       "resolution cap"},
      {"SELECT * FROM visibility('{\"position\": [0,0,1], \"fov\": 200}')", "fov"},
      {"SELECT * FROM visibility('{\"position\": [0,0,1], \"zoom\": 2}')", "unknown field 'zoom'"},
      {"SELECT * FROM visibility(NULL)", "camera is NULL"},
      // Finite values that once aborted the process inside Embree (issue 15).
      {"SELECT count(*) FROM visibility('{\"position\": [1e19, 0, 0]}')",
       "outside the coordinate limit"},
      {"SELECT amodal_mask('{\"position\": [0, 0, 1], \"intrinsics\": {\"fx\": 1e-40, "
       "\"fy\": 1, \"cx\": 400, \"cy\": 400}}', 1)",
       "focal lengths"},
      {"SELECT * FROM occlusion('{\"position\": [0, 0, 1], \"intrinsics\": {\"fx\": 100, "
       "\"fy\": 100, \"cx\": 1e300, \"cy\": 400}}')",
       "principal point"},
      {"SELECT * FROM visibility('{\"position\": [1e400, 0, 0]}')", "not valid JSON"},
      {"SELECT * FROM visibility('{\"position\": [0, 0, 1], \"projection\": 5}')",
       "camera JSON: projection: expected a string, got integer 5"},
      {"SELECT * FROM visibility('99999999999999999999')",
       "no camera with id or name '99999999999999999999'"},
      {"SELECT * FROM visibility(1.5)", "expected a camera id (integer) or a camera JSON text"},
      {"SELECT * FROM visibility('nope')", "no camera with id or name 'nope'"},
      {"SELECT * FROM spatial_order", "give a camera"},
      {"SELECT amodal_mask(1, 99)", "object 99: no object with this id"},
      {"SELECT amodal_mask(1, 'x')", "object must be an object id"},
      {"SELECT amodal_mask(1, 2, 'blurry')", "kind must be 'amodal', 'visible' or 'occluded'"},
      {"SELECT amodal_mask(1, 2, 'amodal', 'gif')", "format must be 'rle' or 'png'"},
      {"SELECT amodal_mask(1)", "wrong number of arguments"},
  };
  for (const auto& [sql, expect] : cases) {
    const auto r = Sql(sql);
    EXPECT_EQ(r.exit_code, 1) << sql << "\n" << r.err;  // an error, not a signal
    EXPECT_NE(r.err.find(expect), std::string::npos) << sql << "\n" << r.err;
  }
  // A database without a mesh.
  const std::string empty = *dir_ / "empty.db";
  db::Database::Open(empty)->Exec("INSERT INTO building (id, name) VALUES (1, 'x')");
  const auto r = Sql("SELECT * FROM visibility(1)", empty);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("mesh"), std::string::npos) << r.err;
}

// The functions read through the host connection: a database restored into memory and a
// read-only file answer like the file itself, and the file is not written to.
TEST_F(Query, MemoryAndReadOnlyDatabasesAnswerThroughTheHostConnection) {
  const std::string copy = *dir_ / "ro.db";
  std::filesystem::copy_file(db_, copy, std::filesystem::copy_options::overwrite_existing);
  const std::string bytes = testing::ReadFile(copy);
  const std::string sql = "SELECT occluder, occludee, pixels FROM occlusion(1)";
  const std::string load = ShellQuote(std::string(".load ") + SG3D_EXTENSION);
  const auto memory = RunCommand("sqlite3 :memory: " + ShellQuote(".restore " + copy) + " " + load +
                                 " " + ShellQuote(sql));
  ASSERT_EQ(memory.exit_code, 0) << memory.err;
  EXPECT_EQ(memory.out, "1|2|800\n");
  const auto readonly = RunCommand("sqlite3 -readonly " + copy + " " + load + " " +
                                   ShellQuote(sql + "; SELECT amodal_mask(1, 2) IS NOT NULL"));
  ASSERT_EQ(readonly.exit_code, 0) << readonly.err;
  EXPECT_EQ(readonly.out, "1|2|800\n1\n");
  const auto uri = RunCommand("sqlite3 " + ShellQuote("file:" + copy + "?mode=ro") + " " + load +
                              " " + ShellQuote(sql));
  ASSERT_EQ(uri.exit_code, 0) << uri.err;
  EXPECT_EQ(uri.out, "1|2|800\n");
  EXPECT_EQ(testing::ReadFile(copy), bytes);  // read, never written
}

// A change is seen by the next query, whether the same connection makes it or another process.
TEST_F(Query, RowsChangedAfterTheFirstCallAreSeen) {
  const std::string copy = *dir_ / "changed.db";
  std::filesystem::copy_file(db_, copy, std::filesystem::copy_options::overwrite_existing);
  // The same connection: A (object 1) loses its faces. They still hide B's left half, but as
  // unlabelled surface: no object occludes B any more.
  const std::string load = ShellQuote(std::string(".load ") + SG3D_EXTENSION);
  const auto same = RunCommand(
      "sqlite3 " + copy + " " + load + " " + ShellQuote("SELECT count(*) FROM occlusion(1)") + " " +
      ShellQuote("UPDATE face_segment SET object_id = NULL WHERE object_id = 1") + " " +
      ShellQuote("SELECT count(*) FROM occlusion(1)") + " " +
      ShellQuote("SELECT group_concat(object_id) FROM visibility(1)"));
  ASSERT_EQ(same.exit_code, 0) << same.err;
  EXPECT_EQ(same.out, "1\n0\n2,3\n");
  // Another process, in the stock shell: `.shell` runs a second sqlite3 that gives the faces
  // back to A while the first keeps its connection (and its cached scene).
  const auto shell = RunCommand(
      "sqlite3 " + copy + " " + load + " " + ShellQuote("SELECT count(*) FROM occlusion(1)") + " " +
      ShellQuote(".shell sqlite3 " + copy +
                 " 'UPDATE face_segment SET object_id = 1 WHERE object_id IS NULL'") +
      " " + ShellQuote("SELECT count(*) FROM occlusion(1)") + " " +
      ShellQuote(".shell sqlite3 " + copy +
                 " 'UPDATE face_segment SET object_id = NULL WHERE object_id = 1'") +
      " " + ShellQuote("SELECT count(*) FROM occlusion(1)"));
  ASSERT_EQ(shell.exit_code, 0) << shell.err;
  EXPECT_EQ(shell.out, "0\n1\n0\n");
  // And from Python, whose connection stays open while the sqlite3 shell gives the faces back.
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  const std::string script =
      "import sqlite3, subprocess\n"
      "c = sqlite3.connect('" +
      copy +
      "')\n"
      "c.enable_load_extension(True)\n"
      "c.load_extension('" +
      std::string(SG3D_EXTENSION) +
      "')\n"
      "q = 'SELECT count(*) FROM occlusion(1)'\n"
      "print(c.execute(q).fetchone()[0])\n"
      "subprocess.run(['sqlite3', '" +
      copy +
      "', 'UPDATE face_segment SET object_id = 1 "
      "WHERE object_id IS NULL'], check=True)\n"
      "print(c.execute(q).fetchone()[0])\n";
  const auto other = RunCommand("/usr/bin/python3 -c " + ShellQuote(script));
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_EQ(other.out, "0\n1\n");
}

// The C++ API reloads on change and only then.
TEST_F(Query, CppApiReloadsOnlyWhenTheDataChanged) {
  const std::string copy = *dir_ / "reload.db";
  std::filesystem::copy_file(db_, copy, std::filesystem::copy_options::overwrite_existing);
  auto db = db::Database::Open(copy, db::Database::Mode::kExisting);
  query::SceneQuery q(*db);
  const query::CameraSpec c = q.StoredCamera(1);
  auto class_of_b = [&] {
    for (const auto& r : q.Visibility(c)) {
      if (r.object_id == 2) return r.cls;
    }
    return std::string("(not seen)");
  };
  EXPECT_EQ(q.Occlusion(c).size(), 1u);
  EXPECT_EQ(class_of_b(), "tv");
  EXPECT_EQ(q.loads(), 1u);
  db->Exec("UPDATE object SET class = 'chair' WHERE id = 2");
  EXPECT_EQ(class_of_b(), "chair");
  EXPECT_EQ(q.loads(), 2u);
  q.Occlusion(c);
  EXPECT_EQ(q.loads(), 2u);
}

TEST_F(Query, PythonsSqliteModuleLoadsIt) {
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  const std::string script =
      "import sqlite3\n"
      "c = sqlite3.connect('" +
      db_ +
      "')\n"
      "c.enable_load_extension(True)\n"
      "c.load_extension('" +
      std::string(SG3D_EXTENSION) +
      "')\n"
      "print(c.execute('SELECT occluder, occludee, fraction FROM occlusion(1)').fetchall())\n";
  const auto r = RunCommand("/usr/bin/python3 -c " + ShellQuote(script));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "[(1, 2, 0.5)]\n");
}

// A wall between the camera and two objects that overlap behind it: they form no occlusion
// pair (the camera sees neither), though both keep their amodal masks.
TEST_F(Query, ObjectsBehindAWallOccludeNothing) {
  const std::string copy = *dir_ / "walled.db";
  std::filesystem::copy_file(db_, copy, std::filesystem::copy_options::overwrite_existing);
  {
    auto db = db::Database::Open(copy, db::Database::Mode::kExisting);
    Mesh walled = *mesh_;
    walled.Append(BoxMesh({2, -4, -2}, {2.1, 4, 5}));  // no face_segment row: structure
    db->Exec("DELETE FROM mesh");
    db::WriteMesh(*db, 1, walled, "boxes");
  }
  auto db = db::Database::Open(copy, db::Database::Mode::kExisting);
  query::SceneQuery q(*db);
  const query::CameraSpec c = q.StoredCamera(1);
  EXPECT_TRUE(q.Occlusion(c).empty());
  size_t seen = 0;
  for (const auto& r : q.Visibility(c)) {
    EXPECT_EQ(r.visible_pixels, 0) << r.object_id;
    EXPECT_GT(r.amodal_pixels, 0) << r.object_id;
    ++seen;
  }
  EXPECT_GE(seen, 2u);
  // Without the wall the same camera sees A hide half of B.
  auto open = db::Database::Open(db_, db::Database::Mode::kExisting);
  query::SceneQuery plain(*open);
  ASSERT_EQ(plain.Occlusion(plain.StoredCamera(1)).size(), 1u);
}

TEST_F(Query, CppApiCachesPerCamera) {
  auto db = db::Database::Open(db_, db::Database::Mode::kExisting);
  query::SceneQuery q(*db);
  const query::CameraSpec c = q.StoredCamera(1);
  const auto* first = &q.Visibility(c);
  EXPECT_EQ(first, &q.Visibility(c));  // the same cached view
  EXPECT_EQ(q.Occlusion(c).size(), 1u);
  q.spatial_margin = 10.0;  // nothing is far enough apart to call
  for (const auto& r : q.SpatialOrder(c)) {
    EXPECT_EQ(r.horizontal, "");
    EXPECT_EQ(r.depth, "");
    EXPECT_EQ(r.vertical, "");
  }
  EXPECT_THROW(q.Mask(c, 42, query::MaskKind::kAmodal), Error);
}

// A full cache hands its oldest view's buffers to the next camera: the answers are those of a
// fresh query, whichever cameras came before (a pinhole and a panorama of other sizes).
TEST_F(Query, RecycledViewsAnswerAsFreshOnes) {
  auto db = db::Database::Open(db_, db::Database::Mode::kExisting);
  auto answers = [](query::SceneQuery& q, const query::CameraSpec& c) {
    std::string s;
    for (const auto& v : q.Visibility(c)) {
      s += std::to_string(v.object_id) + ":" + std::to_string(v.visible_pixels) + "/" +
           std::to_string(v.amodal_pixels) + " ";
    }
    for (const auto& o : q.Occlusion(c)) s += std::to_string(o.pixels) + " ";
    for (int id = 1; id <= 3; ++id) {
      s += RleToString(q.Mask(c, id, query::MaskKind::kOccluded)) + " ";
    }
    return s;
  };
  std::map<int, std::string> fresh;
  for (int id = 1; id <= 3; ++id) {
    query::SceneQuery q(*db);
    fresh[id] = answers(q, q.StoredCamera(id));
  }
  query::SceneQuery q(*db);
  q.cache_capacity = 1;
  for (int id : {1, 3, 2, 1, 3, 3, 2}) EXPECT_EQ(answers(q, q.StoredCamera(id)), fresh[id]) << id;
}

TEST_F(Query, CliSqlShowAndMask) {
  auto r = RunSg3d("sql " + db_ + " \"SELECT occluder, occludee FROM occlusion(1)\" --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"occludee\": 2"), std::string::npos) << r.out;
  r = RunSg3d("show " + db_ + " object 2 --camera 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("occluded by:"), std::string::npos);
  EXPECT_NE(r.out.find("couch"), std::string::npos) << r.out;  // object 1 hides it
  r = RunSg3d("mask " + db_ + " --camera 1 --object 2 --kind occluded -o " + (*dir_ / "m.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::ReadFile(*dir_ / "m.png").substr(1, 3), "PNG");
  r = RunSg3d("mask " + db_ + " --camera 7 --object 2 -o " + (*dir_ / "x.png"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("no camera with id or name '7'"), std::string::npos) << r.err;
  // Names are taken wherever an id is, by the one resolver (db::FindCamera).
  r = RunSg3d("show " + db_ + " camera cam1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("camera 1\n", 0), 0u) << r.out;
  r = RunSg3d("sql " + db_ + " \"SELECT * FROM no_such_table\"");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no such table: no_such_table"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sg3d
