// End-to-end: the real sg3d binary on real files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "db/database.h"
#include "tests/test_support.h"

namespace sg3d {
namespace {

using nlohmann::json;
using testing::ReadFile;
using testing::RunSg3d;
using testing::TempDir;

TEST(Cli, VersionHelpAndUnknownCommand) {
  auto v = RunSg3d("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.out.rfind("sg3d ", 0), 0u);
  auto h = RunSg3d("--help");
  EXPECT_EQ(h.exit_code, 0);
  for (const char* c : {"synth", "ingest", "info", "demo"}) {
    EXPECT_NE(h.out.find(c), std::string::npos) << c;
    auto sub = RunSg3d(std::string(c) + " --help");
    EXPECT_EQ(sub.exit_code, 0) << c;
    EXPECT_NE(sub.out.find("sg3d " + std::string(c)), std::string::npos) << sub.out;
  }
  auto u = RunSg3d("frobnicate");
  EXPECT_NE(u.exit_code, 0);
  EXPECT_EQ(testing::Lines(u.err), 1u);
  auto missing = RunSg3d("ingest");
  EXPECT_NE(missing.exit_code, 0);
}

// The acceptance check, with the default options.
TEST(Cli, SynthIngestInfoOnSeed3) {
  TempDir dir;
  const std::string d = dir / "D";
  auto s = RunSg3d("synth --out " + d + " --seed 3");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  auto i = RunSg3d("ingest " + d + " --db " + d + "/x.db");
  ASSERT_EQ(i.exit_code, 0) << i.err;
  auto info = RunSg3d("info " + d + "/x.db --json");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json j = json::parse(info.out);
  EXPECT_EQ(j["tables"]["building"], 1);
  EXPECT_EQ(j["tables"]["mesh"], 1);
  EXPECT_GE(j["tables"]["camera"].get<int>(), 4);
  EXPECT_EQ(j["schema_version"], db::LatestSchemaVersion());
  ASSERT_EQ(j["stages"].size(), 1u);
  EXPECT_EQ(j["stages"][0]["stage"], "ingest");
  auto gt = db::Database::Open(d + "/gt.db", db::Database::Mode::kExisting);
  auto scalar = [&](const std::string& sql) {
    db::Statement st = gt->Prepare(sql);
    st.Step();
    return st.Int(0);
  };
  EXPECT_GE(scalar("SELECT count(*) FROM room"), 4);
  EXPECT_GE(scalar("SELECT count(*) FROM object"), 20);
  EXPECT_EQ(scalar("SELECT count(*) FROM object o WHERE NOT EXISTS "
                   "(SELECT 1 FROM face_segment f WHERE f.object_id = o.id)"),
            0);
  EXPECT_EQ(scalar("SELECT count(*) FROM pano_instance WHERE stage = 'ground_truth'") > 0, true);
  // The text form too.
  auto text = RunSg3d("info " + d + "/x.db");
  EXPECT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("schema version " + std::to_string(db::LatestSchemaVersion())),
            std::string::npos);
}

// Bad input: one clear line naming the file and the field, a non-zero exit, no rows.
class BadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    auto r = RunSg3d("synth --out " + (*dir_ / "good") + " --seed 2 --rooms 2 --pano-width 128");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }

  // A fresh copy of the good scan to break.
  std::string Copy(const std::string& name) {
    const std::string to = *dir_ / name;
    std::filesystem::remove_all(to);
    std::filesystem::copy(*dir_ / "good", to, std::filesystem::copy_options::recursive);
    return to;
  }
  json Json(const std::string& scan) { return json::parse(ReadFile(scan + "/scan.json")); }
  void Save(const std::string& scan, const json& j) {
    testing::WriteFile(scan + "/scan.json", j.dump(2));
  }

  // Runs ingest and checks the error contract; returns stderr.
  std::string ExpectRefused(const std::string& scan, const std::string& db,
                            const std::vector<std::string>& needles) {
    auto r = RunSg3d("ingest " + scan + " --db " + db);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(testing::Lines(r.err), 1u) << r.err;
    EXPECT_EQ(r.out, "");
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << r.err;
    return r.err;
  }
  // A refused first ingest leaves no database file behind (and so no rows).
  void ExpectNoRows(const std::string& db) {
    EXPECT_FALSE(std::filesystem::exists(db)) << db;
    EXPECT_FALSE(std::filesystem::exists(db + "-wal")) << db;
    if (!std::filesystem::exists(db)) return;
    auto info = RunSg3d("info " + db + " --json");
    ASSERT_EQ(info.exit_code, 0) << info.err;
    const json j = json::parse(info.out);
    for (const char* t : {"building", "camera", "mesh", "stage_run"}) {
      EXPECT_EQ(j["tables"][t], 0) << t;
    }
  }
  static TempDir* dir_;
};
TempDir* BadInput::dir_ = nullptr;

TEST_F(BadInput, MissingMeshFile) {
  const std::string s = Copy("missing-mesh");
  json j = Json(s);
  j["mesh"] = "nope.ply";
  Save(s, j);
  ExpectRefused(s, s + "/x.db", {"scan.json: mesh:", "nope.ply", "not found"});
  ExpectNoRows(s + "/x.db");
}

TEST_F(BadInput, TruncatedPly) {
  const std::string s = Copy("truncated");
  const std::string ply = ReadFile(s + "/mesh.ply");
  testing::WriteFile(s + "/mesh.ply", ply.substr(0, ply.size() / 2));
  ExpectRefused(s, s + "/x.db", {"mesh.ply", "truncated"});
  ExpectNoRows(s + "/x.db");
}

TEST_F(BadInput, FaceIndexOutOfRange) {
  const std::string s = Copy("bad-index");
  testing::WriteFile(s + "/mesh.ply",
                     "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
                     "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 7\n");
  ExpectRefused(s, s + "/x.db", {"mesh.ply", "face 1", "vertex index 7 out of range"});
  ExpectNoRows(s + "/x.db");
}

TEST_F(BadInput, NanVertex) {
  const std::string s = Copy("nan");
  testing::WriteFile(s + "/mesh.ply",
                     "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                     "end_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  ExpectRefused(s, s + "/x.db", {"mesh.ply", "vertex 1", "coordinate y", "finite"});
  ExpectNoRows(s + "/x.db");
}

TEST_F(BadInput, NonUnitQuaternion) {
  const std::string s = Copy("quaternion");
  json j = Json(s);
  j["panoramas"][1]["world_from_camera"]["rotation"] = {1, 1, 0, 0};
  Save(s, j);
  ExpectRefused(s, s + "/x.db",
                {"scan.json", "panoramas[1].world_from_camera.rotation", "unit quaternion"});
  ExpectNoRows(s + "/x.db");
}

TEST_F(BadInput, PanoramaNotTwoToOne) {
  const std::string s = Copy("aspect");
  json j = Json(s);
  j["panoramas"][0]["width"] = 100;
  Save(s, j);
  ExpectRefused(s, s + "/x.db", {"scan.json", "panoramas[0]", "width = 2 x height"});
  ExpectNoRows(s + "/x.db");
}

TEST_F(BadInput, WrongTypeInScanJson) {
  const std::string s = Copy("type");
  json j = Json(s);
  j["panoramas"][0]["height"] = "64";
  Save(s, j);
  ExpectRefused(s, s + "/x.db",
                {"scan.json", "panoramas[0].height", "expected a positive integer, got string"});
  ExpectNoRows(s + "/x.db");
  testing::WriteFile(s + "/scan.json", "{\"mesh\": ");
  ExpectRefused(s, s + "/y.db", {"scan.json", "not valid JSON"});
}

// Issue 15: values that once passed ingest and broke later stages, or wrote outside a folder.
TEST_F(BadInput, CameraValuesAndNamesBeyondTheLimits) {
  const std::string s = Copy("limits");
  const json good = Json(s);
  json j = good;
  j["panoramas"][0]["world_from_camera"]["position"][0] = 1e19;
  Save(s, j);
  ExpectRefused(s, s + "/a.db",
                {"scan.json", "panoramas[0].world_from_camera.position", "limit of ±1e6 m"});
  for (const std::string& name :
       std::vector<std::string>{"../../x", std::string("a\0b", 3), "a/b", ".."}) {
    j = good;
    j["panoramas"][0]["name"] = name;
    Save(s, j);
    ExpectRefused(s, s + "/b.db", {"scan.json", "panoramas[0].name"});
  }
  // 1e400 is no double: a clear line, not an internal error.
  std::string text = good.dump(2);
  const size_t at = text.find("\"width\"");
  text.replace(at, std::string("\"width\"").size(), "\"huge\": 1e400, \"width\"");
  testing::WriteFile(s + "/scan.json", text);
  const std::string err = ExpectRefused(s, s + "/c.db", {"scan.json", "not valid JSON"});
  EXPECT_EQ(err.find("internal error"), std::string::npos) << err;
  ExpectNoRows(s + "/a.db");
}

// Issue 15: an image cut short passes libjpeg with only a warning; one replaced after ingest
// would be used unnoticed.
TEST_F(BadInput, ImagesCutShortOrChangedAfterIngest) {
  const std::string s = Copy("images");
  const json j = Json(s);
  const std::string image = s + "/" + j["panoramas"][0]["file"].get<std::string>();
  const std::string bytes = ReadFile(image);
  testing::WriteFile(image, bytes.substr(0, bytes.size() / 2));
  ExpectRefused(s, s + "/a.db", {"scan.json", "panoramas[0]", "cut short"});
  ExpectNoRows(s + "/a.db");
  testing::WriteFile(image, bytes);
  ASSERT_EQ(RunSg3d("build " + s + " --db " + s + "/b.db --until frame").exit_code, 0);
  std::string other = bytes;
  other[other.size() / 2] ^= 0x55;  // same size, same header: another picture
  testing::WriteFile(image, other);
  // A frame name edited by hand to leave the output folder.
  testing::RunCommand("sqlite3 " + s +
                      "/b.db \"UPDATE frame SET name = '../../escaped' WHERE id = 1\"");
  const auto esc = RunSg3d("frames export " + s + "/b.db --out " + s + "/out/a");
  EXPECT_NE(esc.err.find("name '../../escaped' is not a file name"), std::string::npos) << esc.err;
  EXPECT_FALSE(std::filesystem::exists(s + "/escaped.jpg"));
  testing::RunCommand("sqlite3 " + s +
                      "/b.db \"UPDATE frame SET name = 'pano_000_ok' WHERE id = 1\"");
  for (const std::string args : {"frames export " + s + "/b.db --out " + s + "/frames",
                                 "plot " + s + "/b.db --camera 1 -o " + s + "/p.png",
                                 "build --db " + s + "/b.db --from detect --detector centernet"}) {
    const auto r = RunSg3d(args);
    if (args.find("centernet") != std::string::npos &&
        r.err.find("model file missing") != std::string::npos) {
      continue;  // no detector model on this machine: the check before it is what refused
    }
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(testing::Lines(r.err), 1u) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("the file changed since ingest"), std::string::npos) << args << r.err;
  }
}

TEST_F(BadInput, NotADatabase) {
  const std::string s = Copy("not-db");
  testing::WriteFile(s + "/x.db", std::string(5000, 'z'));
  ExpectRefused(s, s + "/x.db", {"x.db", "not a database"});
  EXPECT_EQ(ReadFile(s + "/x.db"), std::string(5000, 'z'));
}

TEST_F(BadInput, NewerSchemaDatabase) {
  const std::string s = Copy("newer");
  {
    auto db = db::Database::Open(s + "/x.db");
    db->Exec("PRAGMA user_version = 42");
  }
  ExpectRefused(s, s + "/x.db", {"x.db", "schema version 42", "newer"});
  auto info = RunSg3d("info " + s + "/x.db");
  EXPECT_NE(info.exit_code, 0);
  EXPECT_NE(info.err.find("schema version 42"), std::string::npos);
}

// Another application's SQLite file (user_version 1, as sg3d's first schema) is refused by
// every command with one line, and left byte for byte as it was.
TEST_F(BadInput, ForeignDatabaseIsRefusedByEveryCommand) {
  const std::string s = Copy("foreign");
  const std::string db = s + "/notes.db";
  ASSERT_EQ(testing::RunCommand("sqlite3 " + db +
                                " 'CREATE TABLE notes (x); INSERT INTO notes VALUES (1);"
                                " PRAGMA user_version = 1'")
                .exit_code,
            0);
  const std::string bytes = ReadFile(db);
  for (const std::string args :
       {"ingest " + s + " --db " + db, "build --db " + db + " --from frame", "info " + db,
        "set " + db + " room 1 name x", "plot " + db + " --floor 0 -o " + s + "/p.png",
        "sql " + db + " 'SELECT 1'", "show " + db + " object 1",
        "frames export " + db + " --out " + s + "/frames", "eval --gt " + db + " --pred " + db}) {
    const auto r = RunSg3d(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(testing::Lines(r.err), 1u) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("notes.db: not an sg3d database"), std::string::npos) << args << r.err;
    EXPECT_EQ(ReadFile(db), bytes) << args;
  }
  EXPECT_FALSE(std::filesystem::exists(db + "-wal"));
}

TEST_F(BadInput, FailedIngestKeepsAnExistingDatabaseAsItWas) {
  const std::string s = Copy("keep");
  ASSERT_EQ(RunSg3d("ingest " + s + " --db " + s + "/x.db").exit_code, 0);
  const std::string before = RunSg3d("info " + s + "/x.db --json").out;
  json j = Json(s);
  j["mesh"] = "gone.ply";
  Save(s, j);
  ExpectRefused(s, s + "/x.db", {"gone.ply"});
  EXPECT_EQ(RunSg3d("info " + s + "/x.db --json").out, before);
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// Two processes creating one new database at once: both succeed (the second waits for the
// first's migration instead of running it again).
TEST(Concurrency, TwoCreatorsOfOneDatabaseBothSucceed) {
  testing::TempDir dir;
  ASSERT_EQ(
      testing::RunSg3d("synth --out " + dir / "scan" + " --rooms 2 --pano-width 128").exit_code, 0);
  for (int trial = 0; trial < 6; ++trial) {
    const std::string db = dir / ("race" + std::to_string(trial) + ".db");
    const std::string one = std::string(SG3D_BINARY) + " ingest " + dir / "scan" + " --db " + db;
    // The first's error lines go to a file, the second's to this test's stderr: a failure
    // shows both.
    const std::string first_err = db + ".first.err";
    const auto r = testing::RunCommand(one + " > /dev/null 2> " + first_err + " & a=$!; " + one +
                                       " > /dev/null & b=$!; wait $a; ra=$?; wait $b; rb=$?;"
                                       " echo rc=$ra,$rb");
    EXPECT_NE(r.out.find("rc=0,0"), std::string::npos)
        << r.out << "first: " << testing::ReadFile(first_err) << "second: " << r.err;
    EXPECT_EQ(r.out.find("error"), std::string::npos) << r.out;
  }
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// Commands that only read never write: not to a foreign file, not to an empty one, not to an
// sg3d database (no WAL switch, no migration).
TEST(ReadOnly, ReadersNeverWrite) {
  testing::TempDir dir;
  testing::WriteFile(dir / "empty.db", "");
  auto r = testing::RunSg3d("info " + dir / "empty.db");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("empty.db: not an sg3d database (it is empty)"), std::string::npos) << r.err;
  EXPECT_EQ(testing::ReadFile(dir / "empty.db"), "");
  // A rollback-journal sg3d database stays one after info, show and plot.
  const std::string db = dir / "x.db";
  db::Database::Open(db)->Exec(
      "INSERT INTO building (id, name) VALUES (1, 'b'); PRAGMA journal_mode = DELETE");
  const std::string bytes = testing::ReadFile(db);
  for (const std::string args : {"info " + db, "show " + db + " object 1",
                                 "plot " + db + " --floor 0 -o " + dir / "p.png"}) {
    testing::RunSg3d(args);
    EXPECT_EQ(testing::ReadFile(db), bytes) << args;
  }
  // A read-only folder: readers work; writers say why they cannot.
  if (geteuid() != 0) {
    std::filesystem::permissions(
        dir.path(), std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
    EXPECT_EQ(testing::RunSg3d("info " + db).exit_code, 0);
    std::filesystem::permissions(dir.path(), std::filesystem::perms::owner_all);
  }
  // migrate upgrades what readers will not.
  r = testing::RunSg3d("migrate " + db);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("schema version " + std::to_string(db::LatestSchemaVersion())),
            std::string::npos);
}

}  // namespace
}  // namespace sg3d
