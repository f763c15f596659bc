#include "datasets/ingest.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "pipeline/build.h"
#include "scan/mesh_io.h"
#include "scan/scan.h"
#include "synth/synth.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d {
namespace {

IngestResult IngestScan(const std::string& dir, db::Database& db) {
  IngestOptions o;
  o.scan_dir = dir;
  return RunStage(db, "ingest", &RunIngest, o);
}

using nlohmann::json;
using testing::TempDir;

// A small synthetic scan: 2 rooms, 128 × 64 panoramas.
void MakeScan(const std::string& dir) {
  SynthOptions o;
  o.seed = 11;
  o.rooms = 2;
  o.pano_width = 128;
  Synthesize(dir, o);
}

json ReadJson(const std::string& path) { return json::parse(testing::ReadFile(path)); }
void WriteJson(const std::string& path, const json& j) { testing::WriteFile(path, j.dump(2)); }

int64_t Rows(db::Database& db, const std::string& table) {
  return testing::Int(db, "SELECT count(*) FROM " + table);
}

class IngestTest : public ::testing::Test {
 protected:
  void SetUp() override { MakeScan(scan_dir()); }
  std::string scan_dir() const { return dir_ / "scan"; }
  std::string scan_json() const { return dir_ / "scan/scan.json"; }
  TempDir dir_;
};

TEST_F(IngestTest, WritesBuildingCamerasAndMesh) {
  auto db = db::Database::Open(dir_ / "x.db");
  const IngestResult r = IngestScan(scan_dir(), *db);
  const Scan scan = ReadScan(scan_dir());
  EXPECT_EQ(Rows(*db, "building"), 1);
  EXPECT_EQ(Rows(*db, "camera"), static_cast<int64_t>(scan.panoramas.size()));
  EXPECT_EQ(Rows(*db, "stage_run"), 1);
  const Mesh stored = db::ReadMesh(*db);
  const Mesh file = ReadMesh(scan.mesh_path);
  EXPECT_EQ(stored.faces, file.faces);
  EXPECT_EQ(stored.vertices, file.vertices);
  EXPECT_EQ(r.faces, file.NumFaces());
  // The pose lands in the camera row exactly as scan.json gives it.
  db::Statement s = db->Prepare(
      "SELECT px, py, pz, qw, qx, qy, qz, projection, width, height, fov_h, image_checksum "
      "FROM camera WHERE name = ?1");
  s.BindAll(scan.panoramas[0].name);
  ASSERT_TRUE(s.Step());
  const Pose& p = scan.panoramas[0].world_from_camera;
  EXPECT_DOUBLE_EQ(s.Double(0), p.position.x());
  EXPECT_DOUBLE_EQ(s.Double(2), p.position.z());
  EXPECT_NEAR(s.Double(3), p.rotation.w(), 1e-12);
  EXPECT_EQ(s.Text(7), "equirectangular");
  EXPECT_EQ(s.Int(8), 128);
  EXPECT_EQ(s.Int(9), 64);
  EXPECT_DOUBLE_EQ(s.Double(10), 360.0);
  EXPECT_EQ(s.Text(11).size(), 16u);
}

TEST_F(IngestTest, ReingestReplacesTheBuilding) {
  auto db = db::Database::Open(dir_ / "x.db");
  IngestScan(scan_dir(), *db);
  IngestScan(scan_dir(), *db);
  EXPECT_EQ(Rows(*db, "building"), 1);
  EXPECT_EQ(Rows(*db, "mesh"), 1);
  EXPECT_EQ(Rows(*db, "stage_run"), 2);
}

TEST_F(IngestTest, PinholeImagesGetIntrinsicsAndFov) {
  json j = ReadJson(scan_json());
  j["images"] = json::array({{{"name", "photo"},
                              {"file", j["panoramas"][0]["file"]},
                              {"width", 128},
                              {"height", 64},
                              {"intrinsics", {{"fx", 64}, {"fy", 64}, {"cx", 64}, {"cy", 32}}},
                              {"world_from_camera", j["panoramas"][0]["world_from_camera"]}}});
  WriteJson(scan_json(), j);
  auto db = db::Database::Open(dir_ / "x.db");
  IngestScan(scan_dir(), *db);
  db::Statement s = db->Prepare("SELECT projection, fov_h, fx FROM camera WHERE name = 'photo'");
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.Text(0), "pinhole");
  EXPECT_NEAR(s.Double(1), 90.0, 1e-9);  // 2 atan(64 / 64)
  EXPECT_DOUBLE_EQ(s.Double(2), 64.0);
}

// A pinhole image's lens distortion (OpenCV's k1 k2 p1 p2 k3) is stored with its intrinsics and
// read back by the pipeline's camera reader; a lens that folds over inside the image is refused
// naming the field.
TEST_F(IngestTest, PinholeLensDistortionIsStoredAndAFoldingLensRefused) {
  json j = ReadJson(scan_json());
  json image = {{"name", "photo"},
                {"file", j["panoramas"][0]["file"]},
                {"width", 128},
                {"height", 64},
                {"intrinsics",
                 {{"fx", 64}, {"fy", 64}, {"cx", 64}, {"cy", 32}, {"k1", -0.05}, {"p2", 0.001}}},
                {"world_from_camera", j["panoramas"][0]["world_from_camera"]}};
  j["images"] = json::array({image});
  WriteJson(scan_json(), j);
  {
    auto db = db::Database::Open(dir_ / "x.db");
    IngestScan(scan_dir(), *db);
    db::Statement s = db->Prepare("SELECT k1, k2, p2 FROM camera WHERE name = 'photo'");
    ASSERT_TRUE(s.Step());
    EXPECT_DOUBLE_EQ(s.Double(0), -0.05);
    EXPECT_DOUBLE_EQ(s.Double(1), 0.0);
    EXPECT_DOUBLE_EQ(s.Double(2), 0.001);
    bool found = false;
    for (const db::PanoramaRow& c : db::ReadCameraImages(*db)) {
      if (c.name != "photo") continue;
      found = true;
      ASSERT_TRUE(c.pinhole);
      EXPECT_DOUBLE_EQ(c.pinhole->distortion().k1, -0.05);
      EXPECT_TRUE(c.Model().is_pinhole());
    }
    EXPECT_TRUE(found);
    // WriteScan keeps the lens.
    Scan scan = ReadScan(scan_dir());
    WriteScan(scan);
    EXPECT_DOUBLE_EQ(ReadScan(scan_dir()).images.at(0).intrinsics->distortion.p2, 0.001);
  }
  image["intrinsics"]["k1"] = -40;
  j["images"] = json::array({image});
  WriteJson(scan_json(), j);
  const std::string e = testing::ErrorOf([&] { ReadScan(scan_dir()); });
  EXPECT_NE(e.find("images[0].intrinsics: the lens distortion does not invert"), std::string::npos)
      << e;
}

TEST_F(IngestTest, FailedIngestLeavesThePreviousContent) {
  auto db = db::Database::Open(dir_ / "x.db");
  IngestScan(scan_dir(), *db);
  json j = ReadJson(scan_json());
  j["panoramas"][1]["world_from_camera"]["rotation"] = {1, 1, 0, 0};
  WriteJson(scan_json(), j);
  EXPECT_THROW(IngestScan(scan_dir(), *db), Error);
  EXPECT_EQ(Rows(*db, "building"), 1);
  EXPECT_EQ(Rows(*db, "mesh"), 1);
  EXPECT_EQ(Rows(*db, "stage_run"), 1);
}

TEST_F(IngestTest, ImageSizeMustMatchTheDeclaredOne) {
  json j = ReadJson(scan_json());
  j["panoramas"][0]["width"] = 256;
  j["panoramas"][0]["height"] = 128;
  WriteJson(scan_json(), j);
  auto db = db::Database::Open(dir_ / "x.db");
  try {
    IngestScan(scan_dir(), *db);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("panoramas[0]: image 'pano/pano_000.jpg' is 128x64"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(Rows(*db, "building"), 0);
}

TEST_F(IngestTest, DuplicateNamesAndMissingFieldsAreRefused) {
  json j = ReadJson(scan_json());
  j["panoramas"][1]["name"] = j["panoramas"][0]["name"];
  WriteJson(scan_json(), j);
  try {
    ReadScan(scan_dir());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("panoramas[1].name: duplicate camera name"),
              std::string::npos)
        << e.what();
  }
  j = ReadJson(scan_json());
  j["panoramas"][1].erase("world_from_camera");
  WriteJson(scan_json(), j);
  try {
    ReadScan(scan_dir());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("panoramas[1].world_from_camera: required field"),
              std::string::npos)
        << e.what();
  }
}

TEST(ScanFormat, WriteThenReadRoundTrip) {
  TempDir dir;
  testing::WriteFile(dir / "m.ply", "");
  testing::WriteFile(dir / "p.jpg", "");
  Scan s;
  s.dir = dir.path();
  s.name = "round trip";
  s.mesh_file = "m.ply";
  ScanCamera c;
  c.name = "p";
  c.file = "p.jpg";
  c.width = 64;
  c.height = 32;
  c.world_from_camera = LevelPose({1, 2, 3}, 0.7);
  s.panoramas.push_back(c);
  WriteScan(s);
  const Scan back = ReadScan(dir.path());
  EXPECT_EQ(back.name, "round trip");
  ASSERT_EQ(back.panoramas.size(), 1u);
  EXPECT_NEAR((back.panoramas[0].world_from_camera.position - c.world_from_camera.position).norm(),
              0, 1e-12);
  EXPECT_NEAR(
      back.panoramas[0].world_from_camera.rotation.angularDistance(c.world_from_camera.rotation), 0,
      1e-9);
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// The dataset format table is the one place a reader is added: a throw-away format (a native
// scan kept under inner/, marked by flat.txt) is one entry, read by ingest and the whole build.
TEST(DatasetFormatTable, AThrowAwayFormatBuildsEndToEnd) {
  TempDir dir;
  MakeScan(dir / "b/inner");
  testing::WriteFile(dir / "b/flat.txt", "a flat scan\n");
  DatasetFormats formats = DefaultDatasetFormats();
  formats.push_back({"flat", "a native scan under inner/",
                     [](const std::string& src, const SourceOptions& o) {
                       return ReadScan(src + "/inner", {o.quaternion_tolerance});
                     },
                     [](const std::filesystem::path& d) { return d / "flat.txt"; }, nullptr});
  BuildOptions o;
  o.ingest.scan_dir = dir / "b";
  o.ingest.source.format = "flat";
  EXPECT_NE(testing::ErrorOf([&] { o.ingest.Check(); })
                .find("unknown dataset format 'flat' (formats: native, gibson, 2d3ds, matterport, "
                      "zind, nerfstudio, colmap, scannet)"),
            std::string::npos);
  o.ingest.source.formats = &formats;
  o.detect.oracle_truth = dir / "b/inner/gt.db";  // a non-native building has no truth of its own
  EXPECT_EQ(formats.back().marker(dir / "b"), dir / "b/flat.txt");
  auto db = db::Database::Open(dir / "x.db");
  RunBuild(*db, o, [](const std::string&) {});
  EXPECT_EQ(Rows(*db, "building WHERE source_format = 'flat'"), 1);
  EXPECT_EQ(Rows(*db, "camera"), static_cast<int64_t>(ReadScan(dir / "b/inner").panoramas.size()));
  EXPECT_GT(Rows(*db, "object"), 0);
  EXPECT_GT(Rows(*db, "object_pair"), 0);
}

}  // namespace
}  // namespace sg3d
