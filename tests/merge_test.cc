// Merging two objects or two rooms by hand (db/merge.h, pipeline/review.h, sg3d merge / undo):
// what moves, the numbers that add up exactly (faces, surface and floor areas, instance masks),
// an undo that puts every row back, a failed merge that leaves nothing, and merges made again by
// a rerun of the stage that makes the nodes.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "db/database.h"
#include "pipeline/review.h"
#include "tests/test_support.h"
#include "util/rle.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;
using testing::ErrorOf;
using testing::ExpectSameTables;
using testing::Int;
using testing::Real;
using testing::RunCommand;
using testing::RunSg3d;
using testing::TempDir;

// The tables a merge touches, whole.
std::map<std::string, std::string> Tables(db::Database& db) {
  return testing::DumpTables(
      db, {"SELECT * FROM object ORDER BY id", "SELECT * FROM room ORDER BY id",
        "SELECT * FROM face_segment ORDER BY face_id", "SELECT * FROM pano_instance ORDER BY id",
        "SELECT * FROM attribute ORDER BY id", "SELECT * FROM object_pair ORDER BY 1, 2",
        "SELECT * FROM room_pair ORDER BY 1, 2", "SELECT * FROM voxel ORDER BY 1, 2, 3, 4, 5",
        "SELECT id, room_id FROM camera ORDER BY id"});
}

std::string S(int64_t v) { return std::to_string(v); }

void Quiet(const std::string&) {}

class Merge : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    scan_ = *dir_ / "scan";
    ASSERT_EQ(RunSg3d("synth --out " + scan_ + " --seed 4 --rooms 3 --pano-width 512").exit_code,
              0);
    const auto b = RunSg3d("build " + scan_ + " --db " + (*dir_ / "b.db") + " --frames cube6");
    ASSERT_EQ(b.exit_code, 0) << b.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Copy(const std::string& name) {
    const std::string path = *dir_ / name;
    fs::copy_file(*dir_ / "b.db", path, fs::copy_options::overwrite_existing);
    return path;
  }
  // Two objects with project instances in one panorama: (kept, merged, camera).
  static std::tuple<int64_t, int64_t, int64_t> TwoSeenTogether(db::Database& db) {
    db::Statement s = db.Prepare(
        "SELECT a.object_id, b.object_id, a.camera_id FROM pano_instance a JOIN pano_instance b "
        "ON a.camera_id = b.camera_id AND a.stage = 'project' AND b.stage = 'project' "
        "AND a.object_id < b.object_id ORDER BY a.camera_id, a.object_id, b.object_id LIMIT 1");
    EXPECT_TRUE(s.Step());
    return {s.Int(0), s.Int(1), s.Int(2)};
  }
  static TempDir* dir_;
  static std::string scan_;
};
TempDir* Merge::dir_ = nullptr;
std::string Merge::scan_;

// Faces, surface area and instance pixels add up exactly; the merged object's pairs and voxels
// go, the kept one's are computed again; an undo puts every row of every touched table back.
TEST_F(Merge, ObjectsAddUpAndAnUndoPutsEveryRowBack) {
  auto db = db::Database::Open(Copy("objects.db"), db::Database::Mode::kExisting);
  const auto [kept, merged, camera] = TwoSeenTogether(*db);
  const std::string k = S(kept), m = S(merged);
  db->Exec("INSERT INTO attribute (node_type, node_id, key, value) VALUES ('object', " + m +
           ", 'note', 'left leg')");
  const auto before = Tables(*db);
  const int64_t objects = Int(*db, "SELECT count(*) FROM object");
  const int64_t faces_k = Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + k);
  const int64_t faces_m = Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + m);
  const double area =
      Real(*db, "SELECT sum(surface_area) FROM object WHERE id IN (" + k + ", " + m + ")");
  const double score =
      Real(*db, "SELECT max(score) FROM object WHERE id IN (" + k + ", " + m + ")");
  // The two instances' union, counted by hand.
  uint64_t union_pixels = 0;
  {
    db::Statement s = db->Prepare(
        "SELECT i.mask_rle, c.width, c.height FROM pano_instance i JOIN camera c ON "
        "c.id = i.camera_id WHERE i.stage = 'project' AND i.camera_id = ?1 AND i.object_id IN "
        "(?2, ?3)");
    s.BindAll(camera, kept, merged);
    std::vector<uint8_t> u;
    while (s.Step()) {
      const std::vector<uint8_t> mask = DecodeMask(
          RleFromString(s.Text(0), static_cast<int>(s.Int(2)), static_cast<int>(s.Int(1))));
      if (u.empty()) u.assign(mask.size(), 0);
      for (size_t i = 0; i < mask.size(); ++i) u[i] |= mask[i];
    }
    for (uint8_t v : u) union_pixels += v;
  }

  std::vector<std::string> reran;
  const int64_t change = MergeNodes(*db, {"object", kept, merged, "ann"},
                                    [&](const std::string& l) { reran.push_back(l); });
  ASSERT_EQ(reran.size(), 2u);  // attributes and relations ran again
  EXPECT_EQ(reran[0].rfind("attributes:", 0), 0u) << reran[0];
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object"), objects - 1);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE id = " + m), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + k),
            faces_k + faces_m);
  EXPECT_NEAR(Real(*db, "SELECT surface_area FROM object WHERE id = " + k), area, 1e-9 * area);
  EXPECT_DOUBLE_EQ(Real(*db, "SELECT score FROM object WHERE id = " + k), score);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM pano_instance WHERE object_id = " + m), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM pano_instance WHERE stage = 'project' AND object_id = " +
                         k + " AND camera_id = " + S(camera)),
            1);
  EXPECT_EQ(Int(*db, "SELECT area FROM pano_instance WHERE stage = 'project' AND object_id = " + k +
                         " AND camera_id = " + S(camera)),
            static_cast<int64_t>(union_pixels));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM pano_instance WHERE object_id = " + k +
                         " AND class != (SELECT class FROM object WHERE id = " + k + ")"),
            0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object_pair WHERE " + m + " IN (object_a, object_b)"),
            0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object_pair WHERE " + k + " IN (object_a, object_b)"),
            objects - 2);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM voxel WHERE node_type = 'object' AND node_id = " + m),
            0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM attribute WHERE node_id = " + m), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change WHERE id = " + S(change) +
                         " AND table_name = 'object' AND row_id = " + k +
                         " AND column = 'merge' AND old_value IS NULL AND new_value = " + m +
                         " AND changed_by = 'ann'"),
            1);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object_merge WHERE object_id = " + k), 1);

  // The undo: every row as it was, the undo recorded; the same undo again is refused.
  const auto [type, id] = UndoChange(*db, change, "ann (undo)", Quiet);
  EXPECT_EQ(type, "object");
  EXPECT_EQ(id, kept);
  ExpectSameTables(before, Tables(*db));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object_merge"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change WHERE column = 'merge' AND old_value = " +
                         m + " AND new_value IS NULL AND changed_by = 'ann (undo)'"),
            1);
  EXPECT_NE(ErrorOf([&] { edits::UndoMerge(*db, change, "ann"); }).find("no longer in force"),
            std::string::npos);
  // Undoing the undo merges again.
  const int64_t undo = Int(*db, "SELECT max(id) FROM manual_change");
  UndoChange(*db, undo, "ann", Quiet);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE id = " + m), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + k),
            faces_k + faces_m);
}

// A merge of merges: undone latest first; the earlier one refuses until then.
TEST_F(Merge, ChainsAreUndoneLatestFirst) {
  auto db = db::Database::Open(Copy("chain.db"), db::Database::Mode::kExisting);
  const auto before = Tables(*db);
  db::Statement s = db->Prepare("SELECT id FROM object ORDER BY id LIMIT 3");
  std::vector<int64_t> ids;
  while (s.Step()) ids.push_back(s.Int(0));
  s.Reset();
  ASSERT_EQ(ids.size(), 3u);
  const int64_t first = MergeNodes(*db, {"object", ids[1], ids[2], "ann"}, Quiet);
  const int64_t second = MergeNodes(*db, {"object", ids[0], ids[1], "ann"}, Quiet);
  // The first merge now lives in the object it went into.
  EXPECT_EQ(Int(*db, "SELECT object_id FROM object_merge WHERE change_id = " + S(first)), ids[0]);
  EXPECT_NE(ErrorOf([&] { UndoChange(*db, first, "ann", Quiet); }).find("undo that first"),
            std::string::npos);
  // A split of the united object after both merges: each merge waits for it.
  db::Statement f = db->Prepare("SELECT face_id FROM face_segment WHERE object_id = ?1 LIMIT 1");
  f.BindAll(ids[0]);
  ASSERT_TRUE(f.Step());
  const int64_t split = SplitObject(*db, {ids[0], {f.Int(0)}, "", "ann"}, Quiet).first;
  f.Reset();
  EXPECT_NE(ErrorOf([&] {
              UndoChange(*db, second, "ann", Quiet);
            }).find("a later merge or split (change " + S(split) + ")"),
            std::string::npos);
  UndoChange(*db, split, "ann", Quiet);
  UndoChange(*db, second, "ann", Quiet);
  UndoChange(*db, first, "ann", Quiet);
  ExpectSameTables(before, Tables(*db));
}

// Rooms: faces, objects and cameras move; floor areas add up; an undo puts every row back.
TEST_F(Merge, RoomsAddUpAndAnUndoPutsEveryRowBack) {
  auto db = db::Database::Open(Copy("rooms.db"), db::Database::Mode::kExisting);
  const int64_t kept = Int(*db, "SELECT min(id) FROM room");
  const int64_t merged =
      Int(*db, "SELECT min(id) FROM room WHERE id > " + S(kept) +
                   " AND floor_id IS (SELECT floor_id FROM room WHERE id = " + S(kept) + ")");
  const std::string k = S(kept), m = S(merged), both = "(" + k + ", " + m + ")";
  db->Exec("UPDATE room SET scene_category = 'kitchen' WHERE id = " + k);  // a person's
  const auto before = Tables(*db);
  const int64_t objects = Int(*db, "SELECT count(*) FROM object WHERE room_id IN " + both);
  const int64_t cameras = Int(*db, "SELECT count(*) FROM camera WHERE room_id IN " + both);
  const int64_t faces = Int(*db, "SELECT count(*) FROM face_segment WHERE room_id IN " + both);
  const double floor = Real(*db, "SELECT sum(floor_area) FROM room WHERE id IN " + both);
  ASSERT_GT(cameras, 1);
  const int64_t change = MergeNodes(*db, {"room", kept, merged, "ann"}, Quiet);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room WHERE id = " + m), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE room_id = " + k), objects);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM camera WHERE room_id = " + k), cameras);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE room_id = " + k), faces);
  EXPECT_NEAR(Real(*db, "SELECT floor_area FROM room WHERE id = " + k), floor, 1e-9 * floor);
  EXPECT_EQ(Int(*db, "SELECT scene_category = 'kitchen' FROM room WHERE id = " + k), 1);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room_pair WHERE " + m + " IN (room_a, room_b)"), 0);
  UndoChange(*db, change, "ann", Quiet);
  ExpectSameTables(before, Tables(*db));
}

// Refusals name what was wrong and write nothing.
TEST_F(Merge, RefusalsNameTheNodeAndWriteNothing) {
  auto db = db::Database::Open(Copy("refuse.db"), db::Database::Mode::kExisting);
  const auto before = Tables(*db);
  const int64_t id = Int(*db, "SELECT min(id) FROM object");
  EXPECT_NE(ErrorOf([&] {
              MergeNodes(*db, {"object", id, id, "x"}, Quiet);
            }).find("cannot be merged into itself"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              MergeNodes(*db, {"object", id, 99999, "x"}, Quiet);
            }).find("merge: no object 99999"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              MergeNodes(*db, {"camera", 1, 2, "x"}, Quiet);
            }).find("unknown node type 'camera' (expected object or room)"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { UndoChange(*db, 99999, "x", Quiet); }).find("no change 99999"),
            std::string::npos);
  ExpectSameTables(before, Tables(*db));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change"), 0);
}

// The CLI: a merge killed before its reruns commit leaves the file as it was; a merge survives a
// rerun of the project stage (made again on the new objects, signed as carried over), and the
// carried change can be undone; a room merge survives a rerun of the rooms stage.
TEST_F(Merge, TheCliMergesAtomicallyAndRerunsMakeMergesAgain) {
  const std::string path = Copy("cli.db");
  std::string kept, merged;
  size_t objects = 0, rooms = 0;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    const auto [k, m, camera] = TwoSeenTogether(*db);
    kept = S(k), merged = S(m);
    objects = Int(*db, "SELECT count(*) FROM object");
    rooms = Int(*db, "SELECT count(*) FROM room");
  }
  auto killed = RunCommand("SG3D_KILL_BEFORE_COMMIT=relations " SG3D_BINARY " merge " + path +
                           " object " + kept + " " + merged);
  EXPECT_NE(killed.exit_code, 0);
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM object"), static_cast<int64_t>(objects));
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change"), 0);
  }
  auto r = RunSg3d("merge " + path + " object " + kept + " " + merged + " --by ann");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("object " + merged + " merged into object " + kept), std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("relations:"), std::string::npos) << r.err;
  int64_t united_faces = 0;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    united_faces = Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + kept);
  }
  r = RunSg3d("build --db " + path + " --from project --frames cube6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 people's merges made again"), std::string::npos) << r.out;
  int64_t carried = 0;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM object"), static_cast<int64_t>(objects - 1));
    carried = Int(*db, "SELECT change_id FROM object_merge");
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change WHERE id = " + S(carried) +
                           " AND changed_by = 'ann (carried over)'"),
              1);
    const int64_t now = Int(*db, "SELECT object_id FROM object_merge");
    EXPECT_NEAR(static_cast<double>(
                    Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + S(now))),
                static_cast<double>(united_faces), 0.1 * united_faces);
  }
  // Column changes undo latest first: undoing an earlier one would drop the later one silently.
  {
    const std::string sets = Copy("sets.db");
    ASSERT_EQ(RunSg3d("set " + sets + " object 1 class chair --by ann").exit_code, 0);
    ASSERT_EQ(RunSg3d("set " + sets + " object 1 class couch --by bob").exit_code, 0);
    auto sdb = db::Database::Open(sets, db::Database::Mode::kReadOnly);
    const int64_t first = Int(*sdb, "SELECT min(id) FROM manual_change WHERE column = 'class'"),
                  second = Int(*sdb, "SELECT max(id) FROM manual_change WHERE column = 'class'");
    sdb.reset();
    auto u = RunSg3d("undo " + sets + " " + S(first));
    EXPECT_NE(u.exit_code, 0);
    EXPECT_NE(u.err.find("was changed again by change " + S(second) + " (bob): undo that first"),
              std::string::npos)
        << u.err;
    sdb = db::Database::Open(sets, db::Database::Mode::kReadOnly);
    EXPECT_EQ(testing::Real(*sdb, "SELECT count(*) FROM object WHERE id = 1 AND class = 'couch'"),
              1);
    sdb.reset();
    ASSERT_EQ(RunSg3d("undo " + sets + " " + S(second)).exit_code, 0);
    sdb = db::Database::Open(sets, db::Database::Mode::kReadOnly);
    EXPECT_EQ(testing::Real(*sdb, "SELECT count(*) FROM object WHERE id = 1 AND class = 'chair'"),
              1);
  }
  // The first change no longer applies; the carried one undoes.
  r = RunSg3d("undo " + path + " 1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no longer in force"), std::string::npos) << r.err;
  r = RunSg3d("undo " + path + " " + S(carried));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM object"), static_cast<int64_t>(objects));
  }
  // Rooms: two of one floor merged, then the rooms stage again.
  std::string a, b;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    a = S(Int(*db, "SELECT min(id) FROM room"));
    b = S(Int(*db, "SELECT min(id) FROM room WHERE id > " + a +
                       " AND floor_id IS (SELECT floor_id FROM room WHERE id = " + a + ")"));
  }
  r = RunSg3d("merge " + path + " room " + a + " " + b);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunSg3d("build --db " + path + " --from rooms");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 people's merges made again"), std::string::npos) << r.out;
  auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room"), static_cast<int64_t>(rooms - 1));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room_merge"), 1);
}

// The object with most faces: (id, its faces in order).
std::pair<int64_t, std::vector<int64_t>> Largest(db::Database& db) {
  const int64_t id = Int(db,
                         "SELECT object_id FROM face_segment WHERE object_id IS NOT NULL "
                         "GROUP BY object_id ORDER BY count(*) DESC, object_id LIMIT 1");
  db::Statement s = db.Prepare("SELECT face_id FROM face_segment WHERE object_id = ?1 ORDER BY 1");
  s.BindAll(id);
  std::vector<int64_t> faces;
  while (s.Step()) faces.push_back(s.Int(0));
  return {id, faces};
}

// A split partitions the faces, the surface area and every instance's pixels exactly; the new
// object has its class and its own pairs; an undo puts every row back.
TEST_F(Merge, SplitsPartitionFacesAndPixelsAndAnUndoPutsEveryRowBack) {
  auto db = db::Database::Open(Copy("split.db"), db::Database::Mode::kExisting);
  const auto [id, faces] = Largest(*db);
  const std::string o = S(id);
  const auto before = Tables(*db);
  const int64_t objects = Int(*db, "SELECT count(*) FROM object");
  const double area = Real(*db, "SELECT surface_area FROM object WHERE id = " + o);
  std::map<int64_t, int64_t> pixels;  // camera → the object's project instance area
  {
    db::Statement s = db->Prepare(
        "SELECT camera_id, area FROM pano_instance WHERE stage = 'project' AND object_id = ?1");
    s.BindAll(id);
    while (s.Step()) pixels[s.Int(0)] = s.Int(1);
  }
  ASSERT_GT(pixels.size(), 1u);
  const std::vector<int64_t> half(faces.begin(), faces.begin() + faces.size() / 2);
  std::vector<std::string> reran;
  const auto [change, made] = SplitObject(*db, {id, half, "chair", "ann"},
                                          [&](const std::string& l) { reran.push_back(l); });
  EXPECT_EQ(reran.size(), 2u);
  const std::string n = S(made);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object"), objects + 1);
  EXPECT_EQ(Int(*db, "SELECT class = 'chair' AND review IS NULL FROM object WHERE id = " + n), 1);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + n),
            static_cast<int64_t>(half.size()));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + o),
            static_cast<int64_t>(faces.size() - half.size()));
  EXPECT_NEAR(Real(*db, "SELECT sum(surface_area) FROM object WHERE id IN (" + o + ", " + n + ")"),
              area, 1e-9 * area);
  for (const auto& [camera, total] : pixels) {
    EXPECT_EQ(Int(*db,
                  "SELECT coalesce(sum(area), 0) FROM pano_instance WHERE stage = 'project' "
                  "AND camera_id = " +
                      S(camera) + " AND object_id IN (" + o + ", " + n + ")"),
              total)
        << "camera " << camera;
  }
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM pano_instance WHERE object_id = " + n +
                         " AND class != 'chair'"),
            0);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM pano_instance WHERE object_id = " + n), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object_pair WHERE " + n + " IN (object_a, object_b)"),
            objects);
  EXPECT_EQ(
      Int(*db, "SELECT count(*) FROM manual_change WHERE id = " + S(change) + " AND row_id = " + o +
                   " AND column = 'split' AND new_value = " + n + " AND changed_by = 'ann'"),
      1);
  UndoChange(*db, change, "ann (undo)", Quiet);
  ExpectSameTables(before, Tables(*db));
  EXPECT_NE(ErrorOf([&] { UndoChange(*db, change + 1, "ann", Quiet); }).find("undid a split"),
            std::string::npos);
  // Refusals, each naming the object, none writing.
  const auto refused = Tables(*db);
  auto error = [&](const edits::Split& s) { return ErrorOf([&] { SplitObject(*db, s, Quiet); }); };
  EXPECT_NE(error({id, {}, "", "x"}).find("no faces to split off"), std::string::npos);
  EXPECT_NE(error({id, faces, "", "x"}).find("those are all its"), std::string::npos);
  EXPECT_NE(error({id, {-5}, "", "x"}).find("face -5 is not the object's"), std::string::npos);
  EXPECT_NE(error({id, half, "dragon", "x"}).find("'dragon' is not a COCO class"),
            std::string::npos);
  EXPECT_NE(error({99999, half, "", "x"}).find("split: no object 99999"), std::string::npos);
  ExpectSameTables(refused, Tables(*db));
}

// A split survives a rerun of the project stage: made again on the new object that is the same
// thing, the piece keeps the class it was given and a person's verdict on it.
TEST_F(Merge, ARerunMakesASplitAgain) {
  const std::string path = Copy("split_rerun.db");
  int64_t objects = 0;
  std::string list;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    const auto [id, faces] = Largest(*db);
    objects = Int(*db, "SELECT count(*) FROM object");
    // Its first half, in a file: runs of consecutive ids as ranges, one item per line.
    std::string text;
    for (size_t i = 0, j; i < faces.size() / 2; i = j) {
      for (j = i + 1; j < faces.size() / 2 && faces[j] == faces[j - 1] + 1;) ++j;
      text += S(faces[i]) + (j - i > 1 ? "-" + S(faces[j - 1]) : "") + "\n";
    }
    list = *dir_ / "half.txt";
    testing::WriteFile(list, text);
    auto r = RunSg3d("split " + path + " " + S(id) + " --faces-file " + list + " --class chair");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("split off as object"), std::string::npos) << r.out;
  }
  ASSERT_EQ(RunSg3d("set " + path + " object " + S([&] {
                      auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
                      return Int(*db, "SELECT new_id FROM object_split");
                    }()) +
                    " review accepted")
                .exit_code,
            0);
  auto r = RunSg3d("build --db " + path + " --from project --frames cube6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 people's splits made again"), std::string::npos) << r.out;
  auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object"), objects + 1);
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM object o JOIN object_split s ON s.new_id = o.id WHERE "
                "o.class = 'chair' AND o.review = 'accepted'"),
            1);
  // A list that is not one is refused with the flag's name.
  r = RunSg3d("split " + path + " 1 --faces 3,x");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--faces: 'x' is not a face id or a range A-B of them"), std::string::npos)
      << r.err;
  // A face named twice is one face: the line counts the faces that moved.
  int64_t object = 0, face = 0;
  {
    auto rdb = db::Database::Open(path, db::Database::Mode::kReadOnly);
    object = Int(*rdb, "SELECT object_id FROM face_segment WHERE object_id IS NOT NULL "
                       "GROUP BY object_id HAVING count(*) > 1 ORDER BY object_id LIMIT 1");
    face = Int(*rdb, "SELECT min(face_id) FROM face_segment WHERE object_id = " + S(object));
  }
  r = RunSg3d("split " + path + " " + S(object) + " --faces " + S(face) + "," + S(face) + "," +
              S(face) + "-" + S(face));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("1 faces of object " + S(object) + " split off", 0), 0u) << r.out;
  // A range is bounded before it is expanded.
  r = RunSg3d("split " + path + " " + S(object) + " --faces 0-1000000000000");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--faces: more than 10000000 faces listed"), std::string::npos) << r.err;
}

// A rerun from an earlier stage clears the nodes before the stage that makes them runs: people's
// edits wait in carried_edit (and merges in object_merge / room_merge) and reach the new nodes
// when it does. A waiting merge cannot be undone. Re-ingesting the same mesh keeps them all;
// another mesh drops them.
TEST_F(Merge, EditsWaitForTheStageThatMakesTheirNodes) {
  const std::string path = Copy("wait.db");
  std::string a, b, object;
  int64_t rooms = 0;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    a = S(Int(*db, "SELECT min(id) FROM room"));
    b = S(Int(*db, "SELECT min(id) FROM room WHERE id > " + a +
                       " AND floor_id IS (SELECT floor_id FROM room WHERE id = " + a + ")"));
    object = S(Int(*db, "SELECT min(id) FROM object"));
    rooms = Int(*db, "SELECT count(*) FROM room");
  }
  ASSERT_EQ(RunSg3d("merge " + path + " room " + a + " " + b).exit_code, 0);
  ASSERT_EQ(RunSg3d("set " + path + " room " + a + " scene_category garage").exit_code, 0);
  ASSERT_EQ(RunSg3d("set " + path + " room " + a + " name workshop").exit_code, 0);
  ASSERT_EQ(RunSg3d("set " + path + " object " + object + " review accepted").exit_code, 0);
  const int64_t merge_change = 1;
  // Until the project stage only: the rooms are gone, the room edits wait.
  auto r = RunSg3d("build --db " + path + " --from aggregate --until project --frames cube6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 people's verdicts or classes carried over"), std::string::npos) << r.out;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM room"), 0);
    EXPECT_EQ(Int(*db,
                  "SELECT count(*) FROM carried_edit WHERE node_type = 'room' AND "
                  "scene_category = 'garage' AND name = 'workshop'"),
              1);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM room_merge"), 1);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE review = 'accepted'"), 1);
  }
  r = RunSg3d("undo " + path + " " + S(merge_change));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("a rerun is replacing the rooms"), std::string::npos) << r.err;
  // The rooms stage: the merge made again, then the category and the name on the united room.
  r = RunSg3d("build --db " + path + " --from rooms");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 people's merges made again"), std::string::npos) << r.out;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM room"), rooms - 1);
    EXPECT_EQ(Int(*db,
                  "SELECT count(*) FROM room r JOIN room_merge m ON m.room_id = r.id WHERE "
                  "r.scene_category = 'garage' AND r.scene_category_source = 'manual' AND "
                  "r.name = 'workshop'"),
              1);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM carried_edit"), 0);
  }
  // Re-ingesting the same scan (the same mesh): everything is made again, people's edits too.
  r = RunSg3d("build " + scan_ + " --db " + path + " --frames cube6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 people's merges made again"), std::string::npos) << r.out;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM room"), rooms - 1);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM room WHERE name = 'workshop'"), 1);
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE review = 'accepted'"), 1);
  }
  // Another mesh (the same rooms, its vertices moved): its faces are other faces, so nothing
  // people set on the old one is kept.
  const std::string moved = *dir_ / "moved";
  ASSERT_EQ(
      RunSg3d("synth --out " + moved + " --seed 4 --rooms 3 --pano-width 512 --vertex-noise 0.002")
          .exit_code,
      0);
  r = RunSg3d("build " + moved + " --db " + path + " --frames cube6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room_merge"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM carried_edit"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE review IS NOT NULL"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room WHERE name = 'workshop'"), 0);
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// Three writers at once, each setting one object's class 40 times: every set lands. A writer
// that waits waits its busy timeout; none may fail at once with "database is locked" (a read left
// open before BEGIN IMMEDIATE made SQLite refuse without waiting).
TEST(ConcurrentEdits, EverySetFromParallelWritersLands) {
  testing::TempDir dir;
  const std::string scan = dir / "scan", path = dir / "b.db";
  ASSERT_EQ(testing::RunSg3d("synth --out " + testing::ShellQuote(scan) +
                             " --seed 2 --rooms 2 --pano-width 128")
                .exit_code,
            0);
  ASSERT_EQ(testing::RunSg3d("build " + testing::ShellQuote(scan) + " --db " +
                             testing::ShellQuote(path) + " --frames cube6 --until project")
                .exit_code,
            0);
  const std::string sg3d = testing::ShellQuote(SG3D_BINARY), db = testing::ShellQuote(path);
  std::string script = "fails=0; ";
  for (int object = 1; object <= 3; ++object) {
    script += "(for k in $(seq 1 20); do " + sg3d + " set " + db + " object " +
              std::to_string(object) + " class chair > /dev/null || echo FAIL; " + sg3d + " set " +
              db + " object " + std::to_string(object) +
              " class couch > /dev/null || echo FAIL; done) & ";
  }
  script += "wait";
  const auto r = testing::RunCommand("bash -c " + testing::ShellQuote(script) + " 2>&1");
  EXPECT_EQ(r.out.find("FAIL"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("locked"), std::string::npos) << r.out;
  auto rdb = db::Database::Open(path, db::Database::Mode::kReadOnly);
  EXPECT_EQ(testing::Int(*rdb, "SELECT count(*) FROM manual_change WHERE column = 'class' AND "
                               "row_id IN (1, 2, 3)"),
            120);
}

}  // namespace
}  // namespace sg3d
