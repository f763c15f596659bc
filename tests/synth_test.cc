#include "synth/synth.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/pose_columns.h"
#include "raycast/raycast_scene.h"
#include "scan/mesh_io.h"
#include "scan/scan.h"
#include "tests/test_support.h"
#include "util/rle.h"

namespace sg3d {
namespace {

using testing::ReadFile;
using testing::TempDir;

SynthOptions Small(uint64_t seed) {
  SynthOptions o;
  o.seed = seed;
  o.pano_width = 256;
  return o;
}

using testing::Int;

TEST(Synth, SameSeedSameFilesOtherSeedOtherBuilding) {
  TempDir a, b, c;
  Synthesize(a.path(), Small(5));
  Synthesize(b.path(), Small(5));
  Synthesize(c.path(), Small(6));
  for (const char* f : {"scan.json", "mesh.ply", "pano/pano_000.jpg", "distractors.json"}) {
    EXPECT_EQ(ReadFile(a / f), ReadFile(b / f)) << f;
  }
  EXPECT_NE(ReadFile(a / "mesh.ply"), ReadFile(c / "mesh.ply"));
}

class SynthGroundTruth : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    result_ = Synthesize(dir_->path(), Small(3));
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
  static SynthResult result_;
};
TempDir* SynthGroundTruth::dir_ = nullptr;
SynthResult SynthGroundTruth::result_;

TEST_F(SynthGroundTruth, RoomsObjectsAndFacesAreConsistent) {
  auto db = db::Database::Open(result_.gt_db, db::Database::Mode::kExisting);
  EXPECT_GE(Int(*db, "SELECT count(*) FROM room"), 4);
  EXPECT_GE(Int(*db, "SELECT count(*) FROM object"), 20);
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM object WHERE id NOT IN "
                "(SELECT object_id FROM face_segment WHERE object_id IS NOT NULL)"),
            0);
  // Every face of the mesh has exactly one face_segment row, and every face a room.
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment"), Int(*db, "SELECT face_count FROM mesh"));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE room_id IS NULL"), 0);
  // An object's faces lie in its own room.
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM face_segment f JOIN object o ON o.id = f.object_id "
                "WHERE f.room_id != o.room_id"),
            0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM camera WHERE room_id IS NULL"), 0);
  // Categories can be inferred from what rooms hold.
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM room r WHERE scene_category = 'bathroom' AND NOT "
                "EXISTS (SELECT 1 FROM object WHERE room_id = r.id AND class = 'toilet')"),
            0);
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM room r WHERE scene_category = 'kitchen' AND NOT "
                "EXISTS (SELECT 1 FROM object WHERE room_id = r.id AND class = 'refrigerator')"),
            0);
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM room r WHERE scene_category = 'bedroom' AND NOT "
                "EXISTS (SELECT 1 FROM object WHERE room_id = r.id AND class = 'bed')"),
            0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room WHERE scene_category IS NULL"), 0);
}

// 2D and 3D labels agree: the pixels of a panorama instance, cast from the true pose into the
// scanned mesh, land on that object's faces (up to the vertex noise and holes).
TEST_F(SynthGroundTruth, PanoramaInstancesAgreeWithMeshFaces) {
  auto db = db::Database::Open(result_.gt_db, db::Database::Mode::kExisting);
  const Mesh mesh = db::ReadMesh(*db);
  const RaycastScene scene(mesh);
  std::vector<int64_t> face_object(mesh.NumFaces(), 0);
  {
    db::Statement s = db->Prepare("SELECT face_id, coalesce(object_id, 0) FROM face_segment");
    while (s.Step()) face_object[s.Int(0)] = s.Int(1);
  }
  db::Statement cams =
      db->Prepare("SELECT id, width, height, px, py, pz, qw, qx, qy, qz FROM camera ORDER BY id");
  size_t agree = 0, total = 0, cameras = 0;
  while (cams.Step()) {
    ++cameras;
    const int w = static_cast<int>(cams.Int(1)), h = static_cast<int>(cams.Int(2));
    const Pose pose = db::PoseColumns(cams, 3);
    const auto rays = RaycastScene::PanoramaRays(pose, EquirectangularModel(w, h));
    const auto hits = scene.FirstHits(rays);
    db::Statement inst = db->Prepare(
        "SELECT mask_rle, object_id, area, class, (SELECT class FROM object WHERE id = object_id) "
        "FROM pano_instance WHERE camera_id = ?1 AND stage = 'ground_truth'");
    inst.BindAll(cams.Int(0));
    std::vector<int> owner(static_cast<size_t>(w) * h, 0);
    while (inst.Step()) {
      const Rle rle = RleFromString(inst.Text(0), h, w);
      EXPECT_EQ(static_cast<int64_t>(rle.Area()), inst.Int(2));
      EXPECT_EQ(inst.Text(3), inst.Text(4));  // the instance's class is its object's
      const auto mask = DecodeMask(rle);
      for (size_t i = 0; i < mask.size(); ++i) {
        if (!mask[i]) continue;
        EXPECT_EQ(owner[i], 0) << "instances overlap at pixel " << i;  // masks partition
        owner[i] = 1;
        ++total;
        if (hits[i].face != kInvalidFace && face_object[hits[i].face] == inst.Int(1)) ++agree;
      }
    }
  }
  EXPECT_GE(cameras, 4u);
  ASSERT_GT(total, 1000u);
  EXPECT_GT(static_cast<double>(agree) / total, 0.9) << agree << " of " << total;
}

TEST_F(SynthGroundTruth, ScanPosesCarryRegistrationNoise) {
  const Scan scan = ReadScan(dir_->path());
  auto db = db::Database::Open(result_.gt_db, db::Database::Mode::kExisting);
  db::Statement s = db->Prepare("SELECT px, py, pz, qw, qx, qy, qz FROM camera WHERE name = ?1");
  double sum_sq = 0;
  for (const auto& cam : scan.panoramas) {
    s.BindAll(cam.name);
    ASSERT_TRUE(s.Step());
    const Pose truth = db::PoseColumns(s, 0);
    sum_sq += (truth.position - cam.world_from_camera.position).squaredNorm();
    EXPECT_LT(truth.rotation.angularDistance(cam.world_from_camera.rotation), 5 * M_PI / 180);
  }
  // Default σ 0.02 m per axis: the RMS 3D offset is about 0.035 m.
  const double rms = std::sqrt(sum_sq / scan.panoramas.size());
  EXPECT_GT(rms, 0.005);
  EXPECT_LT(rms, 0.1);
  ASSERT_TRUE(scan.ground_truth_distractors.has_value());
  const auto d = nlohmann::json::parse(ReadFile(*scan.ground_truth_distractors));
  std::set<std::string> kinds;
  for (const auto& e : d["distractors"]) {
    kinds.insert(e["kind"].get<std::string>());
    EXPECT_FALSE(e["faces"].empty());
  }
  EXPECT_EQ(kinds, (std::set<std::string>{"mirror", "picture"}));
}

TEST(Synth, KnobsDoWhatTheySay) {
  TempDir clean, holed;
  SynthOptions o = Small(4);
  o.hole_fraction = 0;
  o.pose_noise_m = 0;
  o.pose_noise_deg = 0;
  o.vertex_noise_m = 0;
  const SynthResult r0 = Synthesize(clean.path(), o);
  o.hole_fraction = 0.05;
  const SynthResult r1 = Synthesize(holed.path(), o);
  // Same building, 5 % of its faces removed.
  EXPECT_EQ(r0.objects, r1.objects);
  EXPECT_NEAR(static_cast<double>(r1.faces) / r0.faces, 0.95, 0.002);
  // No pose noise: the scan's poses are the true ones.
  const Scan scan = ReadScan(clean.path());
  auto db = db::Database::Open(r0.gt_db, db::Database::Mode::kExisting);
  db::Statement s = db->Prepare("SELECT px, py, pz, qw, qx, qy, qz FROM camera WHERE name = ?1");
  s.BindAll(scan.panoramas[0].name);
  ASSERT_TRUE(s.Step());
  EXPECT_NEAR(
      (db::PoseColumns(s, 0).position - scan.panoramas[0].world_from_camera.position).norm(), 0,
      1e-9);
  // No vertex noise: the gt mesh is the written mesh, exactly.
  EXPECT_EQ(db::ReadMesh(*db).vertices, ReadMesh(clean / "mesh.ply").vertices);
}

TEST(Synth, SeveralFloors) {
  TempDir dir;
  SynthOptions o = Small(8);
  o.floors = 2;
  o.rooms = 3;
  const SynthResult r = Synthesize(dir.path(), o);
  auto db = db::Database::Open(r.gt_db, db::Database::Mode::kExisting);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM floor"), 2);
  EXPECT_EQ(Int(*db, "SELECT num_floors FROM building"), 2);
  EXPECT_EQ(Int(*db, "SELECT count(DISTINCT floor_id) FROM room"), 2);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM camera WHERE pz > 3"), 0);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM camera WHERE pz < 3"), 0);
}

}  // namespace
}  // namespace sg3d
