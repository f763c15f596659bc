// sg3d catalog (docs/CATALOG.md): every building's rows, with their references, in one file; a
// building added again replaces its rows; what the catalogue refuses; the camera functions on it.
#include "catalog/catalog.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "db/database.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;
using testing::ErrorOf;
using testing::Int;
using testing::RunSg3d;
using testing::ShellQuote;
using testing::TempDir;

class Catalog : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    for (int i = 1; i <= 3; ++i) {
      std::string scan = *dir_ / "s";
      scan += std::to_string(i);
      ASSERT_EQ(RunSg3d("synth --out " + scan + " --seed " + std::to_string(i + 10) + " --rooms " +
                        std::to_string(i + 1) + " --pano-width 256")
                    .exit_code,
                0);
      const auto b = RunSg3d("build " + scan + " --db " + Db(i) + " --frames cube6");
      ASSERT_EQ(b.exit_code, 0) << b.err;
    }
    // A user attribute on an object, and a manual change, to follow through the renumbering.
    auto db = db::Database::Open(Db(2), db::Database::Mode::kExisting);
    db->Exec(
        "INSERT INTO attribute (node_type, node_id, key, value) "
        "SELECT 'object', max(id), 'checked_by', 'ann' FROM object");
    db->Exec("UPDATE room SET name = 'den' WHERE id = (SELECT min(id) FROM room)");
  }
  static void TearDownTestSuite() { delete dir_; }
  // Appending avoids a GCC 12 false -Wrestrict on "b" + std::string.
  static std::string Db(int i) {
    std::string name = "b";
    name += std::to_string(i);
    return *dir_ / (name + ".db");
  }
  static TempDir* dir_;
};
TempDir* Catalog::dir_ = nullptr;

const char* const kTables[] = {"floor",     "room",      "object",    "camera",       "object_pair",
                               "room_pair", "attribute", "stage_run", "manual_change"};

TEST_F(Catalog, HoldsEveryBuildingsRowsWithTheirReferences) {
  TempDir out;
  const std::string cat = out / "cat.db";
  const CatalogResult r = AddToCatalog(cat, {Db(1), Db(2), Db(3)});
  EXPECT_EQ(r.added, 3u);
  EXPECT_EQ(r.buildings, 3u);
  auto c = db::Database::Open(cat, db::Database::Mode::kReadOnly);
  // Each table holds each building's rows, no more, no fewer.
  for (int i = 1; i <= 3; ++i) {
    auto b = db::Database::Open(Db(i), db::Database::Mode::kReadOnly);
    const int64_t id = Int(*c, "SELECT building_id FROM catalog_source WHERE database_path = '" +
                                   fs::canonical(Db(i)).string() + "'");
    for (const char* t : kTables) {
      EXPECT_EQ(Int(*c, std::string("SELECT count(*) FROM ") + t +
                            " WHERE building_id = " + std::to_string(id)),
                Int(*b, std::string("SELECT count(*) FROM ") + t))
          << t << " of building " << i;
    }
    // The R*Trees hold the building's boxes under the nodes' catalogue ids.
    EXPECT_GT(Int(*b, "SELECT count(*) FROM object_box"), 0);
    EXPECT_EQ(Int(*c, "SELECT count(*) FROM object_box x JOIN object o USING (id) "
                      "WHERE o.building_id = " + std::to_string(id)),
              Int(*b, "SELECT count(*) FROM object_box"));
    EXPECT_EQ(Int(*c, "SELECT round(sum(x.min_x + x.max_z) * 1000) FROM object_box x JOIN object "
                      "o USING (id) WHERE o.building_id = " + std::to_string(id)),
              Int(*b, "SELECT round(sum(min_x + max_z) * 1000) FROM object_box"));
    EXPECT_EQ(Int(*c, "SELECT count(*) FROM room_box x JOIN room r USING (id) "
                      "WHERE r.building_id = " + std::to_string(id)),
              Int(*b, "SELECT count(*) FROM room_box"));
    // An analyst's question gives the building's own answer: chairs per room category.
    const std::string q =
        "SELECT group_concat(n) FROM (SELECT r.scene_category, count(*) AS n FROM object o "
        "JOIN room r ON r.id = o.room_id WHERE o.class = 'chair' %s GROUP BY 1 ORDER BY 1)";
    char in_cat[512], own[512];
    std::snprintf(in_cat, sizeof in_cat, q.c_str(),
                  ("AND o.building_id = " + std::to_string(id)).c_str());
    std::snprintf(own, sizeof own, q.c_str(), "");
    db::Statement a = c->Prepare(in_cat), e = b->Prepare(own);
    ASSERT_TRUE(a.Step() && e.Step());
    EXPECT_EQ(a.Text(0), e.Text(0));
    EXPECT_EQ(a.Text(0).empty(), e.Text(0).empty());
  }
  // References stay within a building.
  EXPECT_EQ(Int(*c,
                "SELECT count(*) FROM object o JOIN room r ON r.id = o.room_id "
                "WHERE r.building_id != o.building_id"),
            0);
  EXPECT_EQ(Int(*c,
                "SELECT count(*) FROM object_pair p JOIN object a ON a.id = p.object_a "
                "JOIN object b ON b.id = p.object_b "
                "WHERE a.building_id != p.building_id OR b.building_id != p.building_id"),
            0);
  EXPECT_EQ(Int(*c,
                "SELECT count(*) FROM camera k JOIN room r ON r.id = k.room_id "
                "WHERE r.building_id != k.building_id"),
            0);
  EXPECT_EQ(Int(*c,
                "SELECT count(*) FROM object WHERE room_id IS NOT NULL AND room_id NOT IN "
                "(SELECT id FROM room)"),
            0);
  EXPECT_EQ(Int(*c,
                "SELECT count(*) FROM stage_run WHERE cleared_by IS NOT NULL AND "
                "cleared_by NOT IN (SELECT id FROM stage_run)"),
            0);
  // The attribute and the manual change follow their rows; catalogue id = own id + offset.
  EXPECT_EQ(Int(*c,
                "SELECT count(*) FROM attribute a JOIN object o ON o.id = a.node_id "
                "JOIN catalog_source s ON s.building_id = o.building_id "
                "WHERE a.key = 'checked_by' AND a.building_id = o.building_id "
                "AND o.id - s.object_offset = (SELECT max(id) FROM object o2 WHERE "
                "o2.building_id = o.building_id) - s.object_offset"),
            1);
  EXPECT_EQ(Int(*c,
                "SELECT count(*) FROM manual_change m JOIN room r ON r.id = m.row_id "
                "WHERE m.table_name = 'room' AND r.name = 'den' AND m.new_value = 'den'"),
            1);
  // The relationship views work across the catalogue.
  EXPECT_EQ(Int(*c, "SELECT count(*) FROM relative_magnitude"),
            2 * Int(*c, "SELECT count(*) FROM object_pair"));
  // The CLI says the same; the stock shell reads the file.
  const auto cli =
      RunSg3d("sql " + ShellQuote(cat) + " \"SELECT count(DISTINCT building_id) FROM object\"");
  EXPECT_NE(cli.out.find("3"), std::string::npos) << cli.out << cli.err;
}

TEST_F(Catalog, ABuildingAddedAgainReplacesItsRowsOnly) {
  TempDir out;
  const std::string cat = out / "cat.db";
  AddToCatalog(cat, {Db(1), Db(2)});
  auto counts = [&] {
    auto c = db::Database::Open(cat, db::Database::Mode::kReadOnly);
    std::map<std::string, int64_t> n;
    for (const char* t : kTables) n[t] = Int(*c, std::string("SELECT count(*) FROM ") + t);
    n["object_box"] = Int(*c, "SELECT count(*) FROM object_box");
    n["room_box"] = Int(*c, "SELECT count(*) FROM room_box");
    // Building 1's objects keep their ids: their sum and their count are unchanged.
    n["building 1 object ids"] = Int(*c, "SELECT sum(id) FROM object WHERE building_id = 1");
    return n;
  };
  const auto before = counts();
  {
    auto c = db::Database::Open(cat, db::Database::Mode::kReadOnly);
    EXPECT_EQ(Int(*c, "SELECT count(*) FROM object WHERE class = 'bench'"), 0);
  }
  // Rebuilt: one object relabelled in building 2's own database.
  {
    auto b = db::Database::Open(Db(2), db::Database::Mode::kExisting);
    b->Exec("UPDATE object SET class = 'bench' WHERE id = (SELECT min(id) FROM object)");
  }
  const CatalogResult r = AddToCatalog(cat, {Db(2)});
  {
    auto b = db::Database::Open(Db(2), db::Database::Mode::kExisting);
    b->Exec(
        "UPDATE object SET class = (SELECT old_value FROM manual_change WHERE column = "
        "'class' ORDER BY id DESC LIMIT 1) WHERE class = 'bench'");
  }
  EXPECT_EQ(r.added, 0u);
  EXPECT_EQ(r.replaced, 1u);
  auto after = counts();
  after["manual_change"] -= 1;  // the relabelling's own record
  EXPECT_EQ(after, before);
  auto c = db::Database::Open(cat, db::Database::Mode::kReadOnly);
  EXPECT_EQ(Int(*c, "SELECT count(*) FROM object WHERE class = 'bench'"), 1);
  EXPECT_EQ(Int(*c, "SELECT count(*) FROM building"), 2);
  // Building 1 kept its ids.
  EXPECT_EQ(Int(*c, "SELECT min(building_id) FROM catalog_source"), 1);
}

TEST_F(Catalog, RefusesWhatItCannotHoldAndWritesNothing) {
  TempDir out;
  const std::string cat = out / "cat.db";
  AddToCatalog(cat, {Db(1)});
  const auto size = fs::file_size(cat);
  // A building of another schema version (an older file, as far as its header says).
  const std::string old = out / "old.db";
  fs::copy_file(Db(3), old);
  {
    auto o = db::Database::Open(old, db::Database::Mode::kExisting);
    o->Exec("PRAGMA user_version = 5");
  }
  std::string e = ErrorOf([&] { AddToCatalog(cat, {Db(2), old}); });
  EXPECT_NE(e.find("schema versions differ"), std::string::npos) << e;
  EXPECT_NE(e.find("old.db (version 5)"), std::string::npos) << e;
  EXPECT_NE(e.find("sg3d migrate"), std::string::npos) << e;
  // A database without a building, a catalogue as a building, a building as the catalogue.
  const std::string empty = out / "empty.db";
  db::Database::Open(empty, db::Database::Mode::kCreate);
  EXPECT_NE(ErrorOf([&] { AddToCatalog(cat, {empty}); }).find("holds 0 buildings"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { AddToCatalog(out / "other.db", {cat}); }).find("is a catalogue"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { AddToCatalog(Db(2), {Db(1)}); }).find("is a building's database"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { AddToCatalog(cat, {out / "missing.db"}); }).find("no such database"),
            std::string::npos);
  auto c = db::Database::Open(cat, db::Database::Mode::kReadOnly);
  EXPECT_EQ(Int(*c, "SELECT count(*) FROM building"), 1);
  EXPECT_GE(fs::file_size(cat), size);
  // A reference of the wrong type or to nothing: refused naming the source, the table, the row
  // and the column, before it could link a row to another building's.
  for (const auto& [update, expected] : std::vector<std::pair<std::string, std::string>>{
           {"UPDATE object SET room_id = 'abc' WHERE id = (SELECT min(id) FROM object)",
            ": room_id = 'abc' is not the id of a room of this database"},
           {"UPDATE object SET room_id = 99999 WHERE id = (SELECT min(id) FROM object)",
            ": room_id = 99999 is not the id of a room of this database"},
           {"UPDATE attribute SET node_id = 'x' WHERE id = (SELECT min(id) FROM attribute)",
            ": node_id = 'x' is not an integer id"}}) {
    const std::string bad = out / "bad.db";
    fs::remove(bad);
    fs::copy_file(Db(3), bad);
    {
      auto b = db::Database::Open(bad, db::Database::Mode::kExisting);
      b->Exec("PRAGMA foreign_keys = OFF");
      if (update.find("attribute") != std::string::npos) {
        b->Exec("INSERT INTO attribute (node_type, node_id, key, value, source) "
                "SELECT 'object', min(id), 'k', 'v', 'manual' FROM object");
      }
      b->Exec(update);
    }
    e = ErrorOf([&] { AddToCatalog(cat, {bad}); });
    EXPECT_NE(e.find(fs::canonical(bad).string() + ": "), std::string::npos) << e;
    EXPECT_NE(e.find(expected), std::string::npos) << e;
  }
  // The CLI: one line, non-zero.
  const auto cli = RunSg3d("catalog " + ShellQuote(cat) + " " + ShellQuote(old));
  EXPECT_NE(cli.exit_code, 0);
  EXPECT_EQ(testing::Lines(cli.err), 1u) << cli.err;
}

// The camera functions need a mesh, which a catalogue does not hold: they refuse, naming the
// building's own database.
TEST_F(Catalog, CameraFunctionsReferToTheBuildingsOwnDatabase) {
  TempDir out;
  const std::string cat = out / "cat.db";
  AddToCatalog(cat, {Db(1), Db(2)});
  auto b = db::Database::Open(Db(2), db::Database::Mode::kReadOnly);
  db::Statement n = b->Prepare("SELECT name FROM building");
  ASSERT_TRUE(n.Step());
  const std::string name = n.Text(0);
  const auto r = RunSg3d(
      "sql " + ShellQuote(cat) + " " +
      ShellQuote("SELECT * FROM visibility('{\"building\": \"" + name + "\", \"camera\": 1}')"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("this is a catalogue"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(fs::canonical(Db(2)).string()), std::string::npos) << r.err;
  const auto plain = RunSg3d("sql " + ShellQuote(cat) + " 'SELECT * FROM occlusion(1)'");
  EXPECT_NE(plain.err.find("catalog_source.database_path"), std::string::npos) << plain.err;
}

}  // namespace
}  // namespace sg3d
