// End-to-end through the real binary: rooms from a scan's label file, the whole graph by
// `sg3d build`, room evaluation, `sg3d set` and `sg3d plot`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "db/database.h"
#include "tests/test_support.h"

namespace sg3d {
namespace {

using nlohmann::json;
using testing::Lines;
using testing::ReadFile;
using testing::RunSg3d;
using testing::TempDir;
using testing::WriteFile;

class GraphCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    scan_ = *dir_ / "scan";
    auto r = RunSg3d("synth --out " + scan_ + " --seed 5 --rooms 3 --pano-width 256");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    db_ = *dir_ / "a.db";
    r = RunSg3d("build " + scan_ + " --db " + db_ + " --frames cube6");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Text(const std::string& db, const std::string& sql) {
    auto d = db::Database::Open(db, db::Database::Mode::kExisting);
    db::Statement s = d->Prepare(sql);
    if (!s.Step() || s.IsNull(0)) return "NULL";
    return s.Text(0);
  }
  static TempDir* dir_;
  static std::string scan_, db_;
};
TempDir* GraphCli::dir_ = nullptr;
std::string GraphCli::scan_, GraphCli::db_;

TEST_F(GraphCli, BuildMakesTheWholeGraphAndEvalScoresTheRooms) {
  EXPECT_EQ(Text(db_, "SELECT count(*) FROM room"), "3");
  EXPECT_EQ(Text(db_, "SELECT count(*) FROM room WHERE scene_category IS NULL"), "0");
  EXPECT_EQ(Text(db_, "SELECT count(*) FROM camera WHERE room_id IS NULL"), "0");
  auto r = RunSg3d("eval --gt " + scan_ + "/gt.db --pred " + db_ + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_TRUE(j["rooms"].is_object()) << r.out;
  for (const char* k : {"mIoU", "over_segmented", "under_segmented", "category_accuracy"}) {
    EXPECT_TRUE(j["rooms"].contains(k)) << k;
  }
  EXPECT_GT(j["rooms"]["mIoU"].get<double>(), 0.9);  // walls and doors: an easy plan
  EXPECT_EQ(j["rooms"]["over_segmented"], 0);
  EXPECT_EQ(j["rooms"]["under_segmented"], 0);
  // The truth against itself: everything perfect.
  r = RunSg3d("eval --gt " + scan_ + "/gt.db --pred " + scan_ +
              "/gt.db --stage ground_truth --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_DOUBLE_EQ(json::parse(r.out)["rooms"]["mIoU"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(json::parse(r.out)["rooms"]["category_accuracy"].get<double>(), 1.0);
}

// object_relation reads object_pair both ways: twice the rows, each pair's reverse with the
// inverse ratios, and "what is within 1 m of X in its room" answered in one WHERE.
TEST_F(GraphCli, ObjectRelationReadsEveryPairBothWays) {
  const std::string pairs = Text(db_, "SELECT count(*) FROM object_pair");
  ASSERT_NE(pairs, "0");
  EXPECT_EQ(Text(db_, "SELECT count(*) FROM object_relation"),
            std::to_string(2 * std::stoi(pairs)));
  EXPECT_EQ(Text(db_,
                 "SELECT count(*) FROM object_relation f JOIN object_relation r ON "
                 "r.subject = f.object AND r.object = f.subject WHERE "
                 "abs(f.volume_ratio * r.volume_ratio - 1) > 1e-9 OR "
                 "f.surface_distance IS NOT r.surface_distance OR f.same_room IS NOT r.same_room"),
            "0");
  // Within 1 m and in the same room: exactly the pairs object_pair has, counted from both ends.
  EXPECT_EQ(Text(db_,
                 "SELECT count(*) FROM object_relation WHERE same_room AND surface_distance < 1"),
            std::to_string(2 * std::stoi(Text(db_,
                                              "SELECT count(*) FROM object_pair WHERE "
                                              "same_room_id IS NOT NULL AND surface_distance < 1"))));
  EXPECT_EQ(Text(db_,
                 "SELECT count(*) FROM object_relation r JOIN object a ON a.id = r.subject JOIN "
                 "object b ON b.id = r.object WHERE r.same_room AND a.room_id IS NOT b.room_id"),
            "0");
}

TEST_F(GraphCli, RoomsFromTheScansLabelFileOverrideSegmentation) {
  // The true rooms as a per-face label file, named in a copy of scan.json.
  const std::string copy = *dir_ / "labelled";
  std::filesystem::copy(scan_, copy, std::filesystem::copy_options::recursive);
  std::vector<std::string> labels(std::stoul(Text(db_, "SELECT face_count FROM mesh")), "-");
  {
    auto gt = db::Database::Open(scan_ + "/gt.db", db::Database::Mode::kExisting);
    db::Statement s =
        gt->Prepare("SELECT f.face_id, r.name FROM face_segment f JOIN room r ON r.id = f.room_id");
    while (s.Step()) labels[s.Int(0)] = s.Text(1);
  }
  std::string text;
  for (const auto& l : labels) text += l + "\n";
  WriteFile(copy + "/rooms.txt", text);
  json scan = json::parse(ReadFile(copy + "/scan.json"));
  scan["rooms"] = "rooms.txt";
  WriteFile(copy + "/scan.json", scan.dump(2));
  const std::string db = *dir_ / "labelled.db";
  auto r = RunSg3d("ingest " + copy + " --db " + db);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunSg3d("build --db " + db + " --from rooms");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("given with the scan"), std::string::npos) << r.out;
  EXPECT_EQ(Text(db, "SELECT count(*) FROM room WHERE source = 'scan' AND floor_id IS NOT NULL"),
            "3");
  // Every face kept its given room.
  auto d = db::Database::Open(db, db::Database::Mode::kExisting);
  db::Statement s =
      d->Prepare("SELECT f.face_id, r.name FROM face_segment f JOIN room r ON r.id = f.room_id");
  size_t n = 0;
  while (s.Step()) {
    EXPECT_EQ(s.Text(1), labels[s.Int(0)]);
    ++n;
  }
  EXPECT_EQ(n, static_cast<size_t>(std::count_if(labels.begin(), labels.end(),
                                                 [](const std::string& l) { return l != "-"; })));
  // Cameras are placed in the rooms the truth says.
  d->Exec("ATTACH DATABASE '" + scan_ + "/gt.db' AS gt");
  db::Statement c = d->Prepare(
      "SELECT count(*) FROM camera c JOIN room r ON r.id = c.room_id "
      "JOIN gt.camera g ON g.name = c.name JOIN gt.room gr ON gr.id = g.room_id "
      "WHERE gr.name != r.name");
  c.Step();
  EXPECT_EQ(c.Int(0), 0);

  // With a category column (a tab, then the scene category): the rooms keep the given
  // categories through the rooms stage, marked as the scan's.
  std::map<std::string, std::string> category;
  {
    auto gt = db::Database::Open(scan_ + "/gt.db", db::Database::Mode::kExisting);
    db::Statement s = gt->Prepare("SELECT name, scene_category FROM room");
    while (s.Step()) category[s.Text(0)] = s.Text(1);
  }
  std::string with_categories;
  for (const auto& l : labels) {
    with_categories += l == "-" ? std::string("-\n") : l + "\t" + category.at(l) + "\n";
  }
  WriteFile(copy + "/rooms.txt", with_categories);
  ASSERT_EQ(RunSg3d("ingest " + copy + " --db " + db).exit_code, 0);
  r = RunSg3d("build --db " + db + " --from rooms");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  {
    auto d2 = db::Database::Open(db, db::Database::Mode::kExisting);
    db::Statement s = d2->Prepare("SELECT name, scene_category, scene_category_source FROM room");
    size_t rooms = 0;
    while (s.Step()) {
      EXPECT_EQ(s.Text(1), category.at(s.Text(0))) << s.Text(0);
      EXPECT_EQ(s.Text(2), "scan");
      ++rooms;
    }
    EXPECT_EQ(rooms, category.size());
  }
  // A category sg3d does not know, or two for one room: one line naming the file and the line.
  ASSERT_NE(labels[0], "-");
  for (const auto& [first, second] :
       {std::pair<std::string, std::string>{"\tpalace", ""}, {"\tkitchen", "\tbedroom"}}) {
    std::string text2 = labels[0] + first + "\n" + labels[0] + second + "\n";
    for (size_t f = 2; f < labels.size(); ++f) text2 += labels[f] + "\n";
    WriteFile(copy + "/rooms.txt", text2);
    r = RunSg3d("ingest " + copy + " --db " + db);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(Lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("rooms.txt: line "), std::string::npos) << r.err;
  }

  // A label file of the wrong length: one line naming it, nothing written.
  WriteFile(copy + "/rooms.txt", "room_0\nroom_1\n");
  const std::string before = Text(db, "SELECT count(*) FROM stage_run");
  r = RunSg3d("ingest " + copy + " --db " + db);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("rooms.txt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 labels"), std::string::npos) << r.err;
  EXPECT_EQ(Text(db, "SELECT count(*) FROM stage_run"), before);
  EXPECT_EQ(Text(db, "SELECT count(*) FROM room"), "3");
}

TEST_F(GraphCli, SetRecordsAManualChangeAndRefusesBadValues) {
  const std::string db = *dir_ / "set.db";
  std::filesystem::copy_file(db_, db);
  auto r = RunSg3d("set " + db + " room 1 scene_category garage --by tester");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(
      Text(db, "SELECT scene_category || ' ' || scene_category_source FROM room WHERE id = 1"),
      "garage manual");
  EXPECT_EQ(Text(db, "SELECT new_value || ' ' || changed_by FROM manual_change"), "garage tester");
  const std::string changes = Text(db, "SELECT count(*) FROM manual_change");
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {"room 1 scene_category garag", "'garag' is not a scene category"},
           {"room 999 scene_category garage", "no room with id 999"},
           {"room 1 volume 3", "no settable column 'volume'"},
           {"table 1 name x", "unknown node type 'table'"},
           {"object 1 material woood", "'woood' is not a material"}}) {
    r = RunSg3d("set " + db + " " + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(Lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << r.err;
  }
  EXPECT_EQ(Text(db, "SELECT count(*) FROM manual_change"), changes);
  r = RunSg3d("set " + db + " object 1 surface_finish matte --attribute");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Text(db, "SELECT value FROM attribute WHERE key = 'surface_finish'"), "matte");
}

TEST_F(GraphCli, PlotDrawsPlansAndPanoramas) {
  auto png_size = [](const std::string& path) {
    const std::string b = ReadFile(path);
    EXPECT_EQ(b.substr(1, 3), "PNG");
    auto be32 = [&](size_t at) {
      return (uint32_t(uint8_t(b[at])) << 24) | (uint32_t(uint8_t(b[at + 1])) << 16) |
             (uint32_t(uint8_t(b[at + 2])) << 8) | uint32_t(uint8_t(b[at + 3]));
    };
    return std::pair<uint32_t, uint32_t>(be32(16), be32(20));
  };
  auto r = RunSg3d("plot " + db_ + " --floor 0 -o " + (*dir_ / "plan.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto plan = png_size(*dir_ / "plan.png");
  EXPECT_GT(plan.first, 200u);
  r = RunSg3d("plot " + db_ + " --camera 1 -o " + (*dir_ / "pano.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(png_size(*dir_ / "pano.png"), (std::pair<uint32_t, uint32_t>(256, 128)));
  // By name, as people call a camera: the same picture.
  r = RunSg3d("plot " + db_ + " --camera pano_000 -o " + (*dir_ / "by-name.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::ReadFile(*dir_ / "by-name.png"), testing::ReadFile(*dir_ / "pano.png"));
  r = RunSg3d("plot " + db_ + " --floor 7 -o " + (*dir_ / "x.png"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no floor 7 (floors: 0)"), std::string::npos) << r.err;
  r = RunSg3d("plot " + db_ + " --camera 999 -o " + (*dir_ / "x.png"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no camera with id or name '999'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "x.png"));
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// sg3d sql runs every statement of its argument, as one transaction: none is left out, and a
// failing one undoes the rest.
TEST(SqlCli, EveryStatementRunsAndAFailureUndoesThemAll) {
  testing::TempDir dir;
  const std::string db = dir / "x.db";
  ASSERT_EQ(testing::RunSg3d("sql " + db + " 'SELECT 1'").exit_code, 1);  // no such file
  db::Database::Open(db)->Exec("INSERT INTO building (id, name) VALUES (1, 'b')");
  auto r = testing::RunSg3d("sql " + db +
                            " \"UPDATE building SET name = 'c'; SELECT name FROM building\"");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(1 rows changed)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("c\n"), std::string::npos) << r.out;
  r = testing::RunSg3d("sql " + db + " \"UPDATE building SET name = 'd'; this is not SQL\"");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(testing::Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("statement 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing was changed"), std::string::npos) << r.err;
  auto check = db::Database::Open(db, db::Database::Mode::kExisting);
  EXPECT_EQ(testing::Int(*check, "SELECT count(*) FROM building WHERE name = 'c'"), 1);
  r = testing::RunSg3d("sql " + db + " 'BEGIN; SELECT 1'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("leave out transaction control"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sg3d
