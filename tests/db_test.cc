#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <regex>
#include <set>

#include "db/database.h"
#include "db/info.h"
#include "db/mesh_store.h"
#include "db/migrations.h"
#include "db/stage_scope.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d::db {
namespace {

using testing::TempDir;

using testing::ErrorOf;
using testing::Int;

TEST(Database, NewDatabaseHasTheWholeSchema) {
  TempDir dir;
  auto db = Database::Open(dir / "x.db");
  EXPECT_EQ(db->SchemaVersion(), LatestSchemaVersion());
  for (const char* t : {"building",       "floor",
                        "room",           "object",
                        "camera",         "mesh",
                        "face_segment",   "frame",
                        "detection",      "pano_instance",
                        "object_pair",    "room_pair",
                        "class",          "class_affordance",
                        "scene_category", "material",
                        "visual_texture", "tactile_texture",
                        "stage_run",      "attribute",
                        "manual_change"}) {
    Statement s =
        db->Prepare("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?1");
    s.BindAll(std::string(t));
    s.Step();
    EXPECT_EQ(s.Int(0), 1) << t;
  }
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM class"), 80);
  EXPECT_EQ(Int(*db, "SELECT count(DISTINCT idx) FROM class"), 80);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM class WHERE name IN ('chair', 'tv', 'toothbrush')"), 3);
  EXPECT_EQ(Int(*db, "SELECT id FROM class WHERE name = 'dining table'"), 67);  // COCO id
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM scene_category"), 19);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM material"), 14);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM visual_texture"), 15);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM tactile_texture"), 21);
  Statement mode = db->Prepare("PRAGMA journal_mode");
  mode.Step();
  EXPECT_EQ(mode.Text(0), "wal");
  EXPECT_EQ(Int(*db, "PRAGMA foreign_keys"), 1);
}

// The schema file is the sum of the migrations: compare what each produces.
TEST(Database, SchemaFileEqualsAppliedMigrations) {
  auto dump = [](sqlite3* h) {
    std::multiset<std::string> out;
    sqlite3_stmt* s;
    sqlite3_prepare_v2(h,
                       "SELECT type || ' ' || name || ' ' || coalesce(sql, '') FROM sqlite_master",
                       -1, &s, nullptr);
    while (sqlite3_step(s) == SQLITE_ROW) {
      std::string row = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
      row = std::regex_replace(row, std::regex("\\s+"), " ");
      out.insert(row);
    }
    sqlite3_finalize(s);
    return out;
  };
  sqlite3* a;
  sqlite3* b;
  sqlite3_open(":memory:", &a);
  sqlite3_open(":memory:", &b);
  for (const Migration& m : Migrations()) {
    ASSERT_EQ(sqlite3_exec(a, std::string(m.sql).c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
        << sqlite3_errmsg(a);
  }
  ASSERT_EQ(sqlite3_exec(b, std::string(CurrentSchemaSql()).c_str(), nullptr, nullptr, nullptr),
            SQLITE_OK)
      << sqlite3_errmsg(b);
  EXPECT_EQ(dump(a), dump(b));
  auto application_id = [](sqlite3* h) {
    sqlite3_stmt* s;
    sqlite3_prepare_v2(h, "PRAGMA application_id", -1, &s, nullptr);
    sqlite3_step(s);
    const int64_t id = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    return id;
  };
  EXPECT_EQ(application_id(a), kApplicationId);
  EXPECT_EQ(application_id(b), kApplicationId);
  sqlite3_close(a);
  sqlite3_close(b);
}

TEST(Database, MigrationsAreNumberedLikeTheirFiles) {
  int expected = 1;
  for (const Migration& m : Migrations()) EXPECT_EQ(m.version, expected++);
  // Every file in migrations/ is registered.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(SG3D_SOURCE_DIR "/migrations")) {
    if (e.path().extension() == ".sql") ++files;
  }
  EXPECT_EQ(files, Migrations().size());
}

TEST(Database, NewerSchemaIsRefusedNamingBothVersions) {
  TempDir dir;
  {
    auto db = Database::Open(dir / "x.db");
    db->Exec("PRAGMA user_version = 99");
  }
  const std::string msg = ErrorOf([&] { Database::Open(dir / "x.db"); });
  EXPECT_NE(msg.find("x.db"), std::string::npos) << msg;
  EXPECT_NE(msg.find("schema version 99"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(" + std::to_string(LatestSchemaVersion()) + ")"), std::string::npos) << msg;
}

TEST(Database, OlderDatabaseIsMigratedOnOpen) {
  TempDir dir;
  {
    sqlite3* h;
    sqlite3_open((dir / "old.db").c_str(), &h);
    // An empty version-0 file, as an older sg3d that predates migration 1 would leave.
    sqlite3_exec(h, "PRAGMA user_version = 0", nullptr, nullptr, nullptr);
    sqlite3_close(h);
  }
  auto db = Database::Open(dir / "old.db");
  EXPECT_EQ(db->SchemaVersion(), LatestSchemaVersion());
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM class"), 80);
}

TEST(Database, NotADatabaseIsRefused) {
  TempDir dir;
  testing::WriteFile(dir / "junk.db", std::string(4096, 'x'));
  const std::string msg = ErrorOf([&] { Database::Open(dir / "junk.db"); });
  EXPECT_NE(msg.find("junk.db"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a database"), std::string::npos) << msg;
  EXPECT_EQ(testing::ReadFile(dir / "junk.db"), std::string(4096, 'x'));  // untouched
}

TEST(Database, ForeignDatabaseIsRefused) {
  TempDir dir;
  {
    sqlite3* h;
    sqlite3_open((dir / "other.db").c_str(), &h);
    sqlite3_exec(h, "CREATE TABLE t (x)", nullptr, nullptr, nullptr);
    sqlite3_close(h);
  }
  EXPECT_NE(ErrorOf([&] { Database::Open(dir / "other.db"); }).find("not an sg3d database"),
            std::string::npos);
}

// Another application's file is refused before anything is written: byte for byte as it was.
TEST(Database, IdentityIsCheckedBeforeAnyWrite) {
  TempDir dir;
  auto make = [&](const std::string& name, const char* sql) {
    sqlite3* h;
    sqlite3_open((dir / name).c_str(), &h);
    sqlite3_exec(h, sql, nullptr, nullptr, nullptr);
    sqlite3_close(h);
    return testing::ReadFile(dir / name);
  };
  // user_version 1, as sg3d's first schema, but none of its tables.
  const std::string foreign = make("foreign.db", "CREATE TABLE notes (x); PRAGMA user_version = 1");
  std::string msg = ErrorOf([&] { Database::Open(dir / "foreign.db"); });
  EXPECT_NE(msg.find("foreign.db: not an sg3d database"), std::string::npos) << msg;
  EXPECT_EQ(testing::ReadFile(dir / "foreign.db"), foreign);
  // Another application's id, even with sg3d's own tables.
  const std::string other = make("other-app.db",
                                 "CREATE TABLE building (x); CREATE TABLE camera (x);"
                                 "CREATE TABLE mesh (x); CREATE TABLE stage_run (x);"
                                 "PRAGMA user_version = 2; PRAGMA application_id = 1234");
  msg = ErrorOf([&] { Database::Open(dir / "other-app.db"); });
  EXPECT_NE(msg.find("application_id 0x000004d2 is another application's"), std::string::npos)
      << msg;
  EXPECT_EQ(testing::ReadFile(dir / "other-app.db"), other);
  EXPECT_FALSE(std::filesystem::exists(dir / "other-app.db-wal"));
}

// A database of schema 2, written before the identity existed, is adopted by migration 3.
TEST(Database, SchemaTwoWithoutIdentityIsAdopted) {
  TempDir dir;
  {
    sqlite3* h;
    sqlite3_open((dir / "v2.db").c_str(), &h);
    for (const Migration& m : Migrations()) {
      if (m.version <= 2) sqlite3_exec(h, std::string(m.sql).c_str(), nullptr, nullptr, nullptr);
    }
    sqlite3_exec(h, "PRAGMA user_version = 2; INSERT INTO building (name) VALUES ('kept')", nullptr,
                 nullptr, nullptr);
    sqlite3_close(h);
  }
  auto db = Database::Open(dir / "v2.db");
  EXPECT_EQ(db->SchemaVersion(), LatestSchemaVersion());
  EXPECT_EQ(Int(*db, "PRAGMA application_id"), kApplicationId);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM building WHERE name = 'kept'"), 1);
}

// The stage scope: one transaction, the writing mark for its length, clears latest first,
// a stage_run row at commit, nothing at all when the stage throws.
TEST(StageScopeTest, ClearsLatestFirstMarksWritingAndRollsBack) {
  TempDir dir;
  auto db = Database::Open(dir / "x.db");
  db->Exec("CREATE TABLE log (what TEXT)");
  const std::vector<StageScope::Clear> clears = {{"toy", "INSERT INTO log VALUES ('first')"},
                                                 {"later", "INSERT INTO log VALUES ('second')"}};
  {
    StageScope scope(*db, "toy", clears);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM stage_writing WHERE stage = 'toy'"), 1);
    scope.ClearOutputs();
    EXPECT_THROW(scope.ClearOutputs(), InternalError);
    scope.Commit("{}", 2, "two lines");
  }
  Statement s =
      db->Prepare("SELECT group_concat(what, ' ') FROM (SELECT what FROM log ORDER BY rowid)");
  s.Step();
  EXPECT_EQ(s.Text(0), "second first");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM stage_writing"), 0);
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM stage_run WHERE stage = 'toy' AND rows_written = 2 "
                "AND started_at LIKE '____-__-__T__:__:__.___Z'"),
            1);
  try {
    StageScope scope(*db, "toy", clears);
    scope.ClearOutputs();
    throw Error("the stage failed");
  } catch (const Error&) {
  }
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM log"), 2);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM stage_run"), 1);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM stage_writing"), 0);
  // Committing without clearing would leave the stage's old rows beside its new ones.
  StageScope forgetful(*db, "toy", clears);
  EXPECT_THROW(forgetful.Commit("{}", 0, ""), InternalError);
}

TEST(Database, MissingFileIsRefusedForReaders) {
  TempDir dir;
  EXPECT_NE(ErrorOf([&] {
              Database::Open(dir / "none.db", Database::Mode::kExisting);
            }).find("no such database file"),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "none.db"));
}

TEST(Database, TransactionRollsBackUnlessCommitted) {
  TempDir dir;
  auto db = Database::Open(dir / "x.db");
  {
    Transaction txn(*db);
    db->Prepare("INSERT INTO building (name) VALUES (?1)").Run("a");
  }
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM building"), 0);
  {
    Transaction txn(*db);
    db->Prepare("INSERT INTO building (name) VALUES (?1)").Run("b");
    txn.Commit();
  }
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM building"), 1);
}

TEST(Database, ErrorsCarrySqliteMessage) {
  TempDir dir;
  auto db = Database::Open(dir / "x.db");
  const std::string msg = ErrorOf([&] { db->Prepare("SELECT nope FROM building"); });
  EXPECT_NE(msg.find("no such column: nope"), std::string::npos) << msg;
  // A constraint: object.class must name a COCO class.
  db->Prepare("INSERT INTO building (name) VALUES ('b')").Run();
  const std::string fk = ErrorOf([&] {
    db->Prepare("INSERT INTO object (building_id, class) VALUES (1, ?1)").Run("unicorn");
  });
  EXPECT_NE(fk.find("FOREIGN KEY constraint failed"), std::string::npos) << fk;
}

TEST(MeshStore, RoundTripAndCorruptionIsDetected) {
  TempDir dir;
  auto db = Database::Open(dir / "x.db");
  db->Prepare("INSERT INTO building (name) VALUES ('b')").Run();
  Mesh m = testing::BoxMesh({0, 0, 0}, {1, 2, 3});
  m.vertex_colors.assign(3 * m.NumVertices(), 7);
  WriteMesh(*db, 1, m, "box.ply");
  const Mesh back = ReadMesh(*db);
  EXPECT_EQ(back.vertices, m.vertices);
  EXPECT_EQ(back.faces, m.faces);
  EXPECT_EQ(back.vertex_colors, m.vertex_colors);
  db->Exec("UPDATE mesh SET vertices = zeroblob(length(vertices))");
  EXPECT_NE(ErrorOf([&] { ReadMesh(*db); }).find("mesh.checksum"), std::string::npos);
  db->Exec("UPDATE mesh SET vertex_count = vertex_count + 1");
  EXPECT_NE(ErrorOf([&] { ReadMesh(*db); }).find("mesh.vertices"), std::string::npos);
  db->Exec("DELETE FROM mesh");
  EXPECT_NE(ErrorOf([&] { ReadMesh(*db); }).find("no mesh"), std::string::npos);
}

TEST(Info, CountsTablesAndStages) {
  TempDir dir;
  auto db = Database::Open(dir / "x.db");
  {
    StageScope scope(*db, "ingest", {});
    scope.ClearOutputs();
    scope.Commit("{\"a\":1}", 3, "ok");
  }
  const DatabaseInfo info = ReadInfo(*db);
  EXPECT_EQ(info.schema_version, LatestSchemaVersion());
  auto it = std::find_if(info.tables.begin(), info.tables.end(),
                         [](const TableCount& t) { return t.name == "class"; });
  ASSERT_NE(it, info.tables.end());
  EXPECT_EQ(it->rows, 80);
  ASSERT_EQ(info.stages.size(), 1u);
  EXPECT_EQ(info.stages[0].stage, "ingest");
  EXPECT_NE(InfoToJson(info).find("\"class\": 80"), std::string::npos);
}

TEST(Views, RelationshipsInBothDirections) {
  TempDir dir;
  auto db = Database::Open(dir / "x.db");
  db->Exec(
      "INSERT INTO building (id, name) VALUES (1, 'b');"
      "INSERT INTO room (id, building_id) VALUES (1, 1);"
      "INSERT INTO object (id, building_id, class) VALUES (1, 1, 'chair'), (2, 1, 'couch');"
      "INSERT INTO object_pair (object_a, object_b, same_room_id, volume_ratio) VALUES (1, 2, 1, "
      "0.25);");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM same_parent_room"), 2);
  Statement s = db->Prepare(
      "SELECT volume_ratio, relation FROM relative_magnitude WHERE object_id = 2 AND other_id = 1");
  ASSERT_TRUE(s.Step());
  EXPECT_DOUBLE_EQ(s.Double(0), 4.0);
  EXPECT_EQ(s.Text(1), "larger");
  EXPECT_THROW(db->Exec("INSERT INTO object_pair (object_a, object_b) VALUES (2, 1)"), Error);
}

}  // namespace
}  // namespace sg3d::db
