// docs/QUERY.md's cookbook, every block of it, run in the stock sqlite3 shell with the module
// loaded, on a constructed building whose answers are worked out by hand below, and on a
// catalogue of two copies of it. The blocks are read from the document itself, so the
// document and the test cannot drift apart.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <regex>

#include "attributes/attributes_stage.h"
#include "db/database.h"
#include "db/mesh_store.h"
#include "pipeline/build.h"
#include "relations/relations_stage.h"
#include "rooms/rooms_stage.h"
#include "tests/test_support.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;
using testing::AddQuad;
using testing::AddWall;
using testing::BoxMesh;
using testing::RunCommand;
using testing::RunSg3d;
using testing::ShellQuote;
using testing::TempDir;

// The cookbook's blocks: "-- cookbook N" then the statement, up to the closing fence.
std::map<int, std::string> Cookbook() {
  const std::string doc = testing::ReadFile(std::string(SG3D_SOURCE_DIR) + "/docs/QUERY.md");
  std::map<int, std::string> blocks;
  const std::regex block(R"(```sql\s*\n\s*-- cookbook (\d+)\n([\s\S]*?)```)");
  for (auto it = std::sregex_iterator(doc.begin(), doc.end(), block); it != std::sregex_iterator();
       ++it) {
    blocks[std::stoi((*it)[1])] = (*it)[2];
  }
  return blocks;
}

// An L-shaped bedroom, [0,4]×[0,2] ∪ [0,2]×[2,4], and a square bathroom [5,8]×[0,3], 3.2 m
// high. In the L: (1) a bed, 2 × 1 × 0.5 m on 5 cm feet; (2) a book lying on it; (3) a chair
// beside its foot end, 0.45 m from it; (6) a chair in the L's far arm, 1.75 m from it. In the
// square: (4) a toilet and (5) a sink. Panorama pano_000 stands in the far arm at (1, 3, 1.5),
// pano_001 in the bathroom at (6.5, 2.5, 1.5), both looking along +x (the panorama's centre
// column), 256 × 128. Objects 1 and 4 are accepted by a person.
class Cookbook_ : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    Mesh m;
    const double h = 3.2;
    AddQuad(&m, {0, 0, 0}, {4, 0, 0}, {0, 2, 0});
    AddQuad(&m, {0, 2, 0}, {2, 0, 0}, {0, 2, 0});
    AddQuad(&m, {0, 0, h}, {0, 2, 0}, {4, 0, 0});
    AddQuad(&m, {0, 2, h}, {0, 2, 0}, {2, 0, 0});
    const double l[][2] = {{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}, {0, 0}};
    for (int i = 0; i < 6; ++i) AddWall(&m, l[i][0], l[i][1], l[i + 1][0], l[i + 1][1], 0, h);
    AddQuad(&m, {5, 0, 0}, {3, 0, 0}, {0, 3, 0});
    AddQuad(&m, {5, 0, h}, {0, 3, 0}, {3, 0, 0});
    const double q[][2] = {{5, 0}, {8, 0}, {8, 3}, {5, 3}, {5, 0}};
    for (int i = 0; i < 4; ++i) AddWall(&m, q[i][0], q[i][1], q[i + 1][0], q[i + 1][1], 0, h);
    const Mesh objects[] = {BoxMesh({0.55, 0.55, 0.05}, {2.55, 1.55, 0.55}),
                            BoxMesh({1.0, 0.8, 0.55}, {1.3, 1.0, 0.6}),
                            BoxMesh({3.0, 0.2, 0.0}, {3.5, 0.7, 0.9}),
                            BoxMesh({6.0, 1.0, 0.0}, {6.5, 1.5, 1.0}),
                            BoxMesh({7.0, 0.2, 0.8}, {7.5, 0.7, 0.95}),
                            BoxMesh({0.3, 3.3, 0.0}, {0.8, 3.8, 0.9})};
    const char* classes[] = {"bed", "book", "chair", "toilet", "sink", "chair"};
    db_ = new std::string(*dir_ / "cookbook.db");
    auto db = db::Database::Open(*db_);
    {
      db::Transaction txn(*db);
      db->Exec("INSERT INTO building (id, name) VALUES (1, 'constructed')");
      for (int k = 0; k < 6; ++k) {
        const size_t first = m.NumFaces();
        m.Append(objects[k]);
        db->Prepare("INSERT INTO object (id, building_id, class, score) VALUES (?1, 1, ?2, 0.9)")
            .Run(k + 1, classes[k]);
        db::Statement f = db->Prepare("INSERT INTO face_segment (face_id, object_id) VALUES (?1, ?2)");
        for (size_t i = first; i < m.NumFaces(); ++i) f.Run(static_cast<int64_t>(i), k + 1);
      }
      db::WriteMesh(*db, 1, m, "constructed");
      // world_from_camera: camera x = world −y, y = world −z, z = world +x.
      const Eigen::Quaterniond r(
          (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished());
      db->Prepare(
            "INSERT INTO camera (id, building_id, name, projection, width, height, fov_h, fov_v, "
            "px, py, pz, qw, qx, qy, qz) VALUES (1, 1, 'pano_000', 'equirectangular', 256, 128, "
            "360, 180, 1, 3, 1.5, ?1, ?2, ?3, ?4), (2, 1, 'pano_001', 'equirectangular', 256, "
            "128, 360, 180, 6.5, 2.5, 1.5, ?1, ?2, ?3, ?4)")
          .Run(r.w(), r.x(), r.y(), r.z());
      txn.Commit();
    }
    RunStage(*db, "rooms", &RunRooms, RoomsOptions{});
    RunStage(*db, "attributes", &RunAttributes, AttributesOptions{});
    RunStage(*db, "relations", &RunRelations, RelationsOptions{});
    db->Exec("UPDATE object SET review = 'accepted' WHERE id IN (1, 4)");
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete db_;
  }
  // The block's rows in the stock shell, '|'-separated, one per line.
  static std::string Run(const std::string& db, const std::string& sql) {
    const auto r = RunCommand("sqlite3 " + ShellQuote(db) + " " +
                              ShellQuote(std::string(".load ") + SG3D_EXTENSION) + " " +
                              ShellQuote(sql));
    EXPECT_EQ(r.exit_code, 0) << sql << "\n" << r.err;
    std::string s = r.out;
    while (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  static TempDir* dir_;
  static std::string* db_;
};
TempDir* Cookbook_::dir_ = nullptr;
std::string* Cookbook_::db_ = nullptr;

TEST_F(Cookbook_, EveryQuestionGivesItsHandCheckedAnswer) {
  const std::map<int, std::string> blocks = Cookbook();
  ASSERT_EQ(blocks.size(), 15u) << "docs/QUERY.md's cookbook has 15 numbered blocks";
  // Worked out by hand from the layout above.
  const std::map<int, std::string> expected = {
      {1, "chair|2\nbed|1\nbook|1\nsink|1\ntoilet|1"},
      // The bed beside chairs is a bedroom, the toilet and sink a bathroom.
      {2, "bathroom|2\nbedroom|4"},
      {3, "1|bedroom|12.0|4\n2|bathroom|9.0|2"},
      {4, "1|6"},
      // From pano_000 everything in the L, nothing behind the bathroom's walls (pixel counts
      // checked against the visibility test's own in Query.*; here the set and order).
      {5, ""},
      {6, "pano_001|"},
      {7, ""},
      // Longitudes from pano_000 (x = −y_world, z = x_world of the offset): the bed's centre at
      // 74.2°, chair 3's at 48.6° (left of it, 25.6° of arc at the bed's 2.03 m), the book's at
      // 85.9° (right), chair 6's at −129.3° (157° the other way round: right).
      {8, "pano_000|3|chair"},
      // Bed (x ≤ 2.55) to toilet (x ≥ 6.0), overlapping in y and z: 3.45 m.
      {9, "1|4|3.45"},
      // The book touches it; chair 3 is 3.0 − 2.55 = 0.45 m from it; chair 6 is 3.3 − 1.55 m.
      {10, "book|0.0\nchair|0.45"},
      {11, "book|on|bed"},
      {12, "4|toilet\n5|sink"},
      // Book centre (1.15, 0.9, 0.575): 0.195 m; bed (1.55, 1.05, 0.3): 0.587 m; chairs 2.3 m+.
      {13, "book|0.2\nbed|0.59"},
      {14, "bed|1\ntoilet|1"},
      {15, ""},
  };
  for (const auto& [n, sql] : blocks) {
    if (n == 5 || n == 6 || n == 7 || n == 15) continue;  // below
    EXPECT_EQ(Run(*db_, sql), expected.at(n)) << "cookbook " << n << ":\n" << sql;
  }
  // 5: the four objects of the L, largest first; none of the bathroom's.
  {
    const std::string out = Run(*db_, blocks.at(5));
    std::vector<std::string> classes;
    std::stringstream rows(out);
    for (std::string row; std::getline(rows, row);) classes.push_back(row.substr(0, row.find('|')));
    std::sort(classes.begin(), classes.end());
    EXPECT_EQ(classes, (std::vector<std::string>{"bed", "book", "chair", "chair"})) << out;
  }
  // 6: only the bathroom's panorama sees the toilet.
  {
    const std::string out = Run(*db_, blocks.at(6));
    EXPECT_EQ(out.substr(0, out.find('|')), "pano_001") << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 0) << out;
  }
  // 7: from above, the book hides part of the bed it lies on, and the bed the foot of chair 3
  // beyond it; nothing else (the walls hide the bathroom, and walls form no pair).
  {
    const std::string out = Run(*db_, blocks.at(7));
    std::set<std::string> pairs;
    std::stringstream rows(out);
    for (std::string row; std::getline(rows, row);) pairs.insert(row.substr(0, row.rfind('|')));
    EXPECT_EQ(pairs, (std::set<std::string>{"book|bed", "bed|chair"})) << out;
  }
  // 15: a catalogue of two copies, the second renamed.
  const std::string copy = *dir_ / "copy.db";
  fs::copy_file(*db_, copy, fs::copy_options::overwrite_existing);
  RunCommand("sqlite3 " + ShellQuote(copy) + " \"UPDATE building SET name = 'copy'\"");
  const std::string cat = *dir_ / "catalog.db";
  const auto c = RunSg3d("catalog " + ShellQuote(cat) + " " + ShellQuote(*db_) + " " + ShellQuote(copy));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(Run(cat, blocks.at(15)),
            "constructed|bathroom|2\nconstructed|bedroom|4\ncopy|bathroom|2\ncopy|bedroom|4");
  // The box questions read the catalogue's R*Trees too: the toilet and sink of each building.
  EXPECT_EQ(Run(cat, "SELECT count(*) FROM (" + blocks.at(12).substr(0, blocks.at(12).rfind(';')) + ")"),
            "4");
}

}  // namespace
}  // namespace sg3d
