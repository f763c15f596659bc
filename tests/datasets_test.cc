// The readers of the datasets' own layouts (docs/DATASETS.md): their conventions against
// hand-computed cases, their errors, and round trips through `sg3d synth --layout`.
#include "datasets/datasets.h"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>

#include "datasets/conventions.h"
#include "db/database.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "framing/image_io.h"
#include "geometry/structure.h"
#include "raycast/raycast_scene.h"
#include "scan/mesh_io.h"
#include "scan/room_labels.h"
#include "scan/scan.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ErrorOf;
using testing::RunSg3d;
using testing::ShellQuote;
using testing::TempDir;
using testing::WriteFile;

void WritePanorama(const std::string& path, int width) {
  fs::create_directories(fs::path(path).parent_path());
  Image8 image;
  image.width = width;
  image.height = width / 2;
  image.channels = 3;
  image.data.assign(static_cast<size_t>(image.width) * image.height * 3, 128);
  WriteColorImage(image, path);
}

// mesh.obj: one triangle, y up as Gibson's meshes are.
void WriteGibsonModel(const std::string& dir, const std::string& poses) {
  fs::create_directories(dir);
  WriteFile(dir + "/mesh.obj", "v 1 2 3\nv 4 5 6\nv 7 8 10\nf 1 2 3\n");
  WriteFile(dir + "/camera_poses.csv", poses);
  WritePanorama(dir + "/" + GibsonPanoramaFile("p0"), 64);
}

// `sg3d synth --layout FORMAT` into `dir` (seed 5): the native scan in dir/native, the
// dataset's folder beside it.
::testing::AssertionResult SynthLayout(const std::string& dir, const std::string& format, int rooms,
                                       int pano_width) {
  const auto r =
      RunSg3d("synth --out " + ShellQuote(dir) + " --layout " + format + " --seed 5 --rooms " +
              std::to_string(rooms) + " --pano-width " + std::to_string(pano_width));
  if (r.exit_code == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << r.err;
}

SourceOptions Options(const std::string& format, const std::string& work) {
  SourceOptions o;
  o.format = format;
  o.work_dir = work;
  return o;
}

TEST(Gibson, PosesAndMeshFollowTheOfficialPipeline) {
  TempDir t;
  // Identity quaternion (x, y, z, w order): the Gibson camera frame is the world's.
  WriteGibsonModel(t / "Model", "p0, 1.5, 2, 3.25, 0, 0, 0, 1\n");
  const Scan scan = ReadSource(t / "Model", Options("gibson", t / "work"));
  ASSERT_EQ(scan.panoramas.size(), 1u);
  const ScanCamera& cam = scan.panoramas[0];
  EXPECT_EQ(cam.name, "p0");
  EXPECT_EQ(cam.width, 64);
  EXPECT_EQ(scan.name, "Model");
  EXPECT_TRUE(cam.world_from_camera.position.isApprox(Eigen::Vector3d(1.5, 2, 3.25)));
  // The panorama's centre looks along Gibson's +y, its top along +z: sg3d's forward (+z) and
  // down (+y) axes are world +y and −z.
  const Eigen::Matrix3d r = cam.world_from_camera.rotation.toRotationMatrix();
  EXPECT_TRUE((r * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((r * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE((r * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  // mesh.obj is turned z up by +90° about x: (x, y, z) → (x, −z, y), exactly.
  const Mesh mesh = ReadScanMesh(scan);
  EXPECT_EQ(mesh.Vertex(0), Eigen::Vector3d(1, -3, 2));
  EXPECT_EQ(mesh.Vertex(2), Eigen::Vector3d(7, -10, 8));
  // A 90° turn about Gibson's z (w = x = y = 0.7071..., order x y z w): the panorama centre
  // then looks along world −x.
  WriteFile(t / "Model/camera_poses.csv", "p0,0,0,0,0,0,0.70710678118654757,0.70710678118654757\n");
  const Scan turned = ReadSource(t / "Model", Options("gibson", t / "work"));
  const Eigen::Matrix3d r2 = turned.panoramas[0].world_from_camera.rotation.toRotationMatrix();
  EXPECT_TRUE((r2 * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitX(), 1e-9));
  // And back: the layout writer's inverse gives the file's quaternion.
  const Eigen::Quaterniond q = Sg3dPoseToGibson(turned.panoramas[0].world_from_camera);
  EXPECT_NEAR(std::abs(q.z()), 0.70710678118654757, 1e-12);
  EXPECT_NEAR(std::abs(q.w()), 0.70710678118654757, 1e-12);
}

TEST(Gibson, BadFilesAreRefusedNamingFileLineAndField) {
  TempDir t;
  WriteGibsonModel(t / "M", "p0,1,2,3,0,0,0,1\n");
  const SourceOptions o = Options("gibson", t / "work");
  WriteFile(t / "M/camera_poses.csv", "p0,1,2,three,0,0,0,1\n");
  std::string e = ErrorOf([&] { ReadSource(t / "M", o); });
  EXPECT_NE(e.find("camera_poses.csv:1: z 'three' is not a finite number"), std::string::npos) << e;
  WriteFile(t / "M/camera_poses.csv", "p0,1,2,3,0,0,0\n");
  e = ErrorOf([&] { ReadSource(t / "M", o); });
  EXPECT_NE(e.find("expected 8 fields (uuid, x, y, z, qx, qy, qz, qw), got 7"), std::string::npos)
      << e;
  WriteFile(t / "M/camera_poses.csv", "p0,1,2,3,0,0,0,2\n");
  e = ErrorOf([&] { ReadSource(t / "M", o); });
  EXPECT_NE(e.find("has norm 2"), std::string::npos) << e;
  // A pose whose panorama the folder lacks is skipped and said; none at all is an error.
  WriteFile(t / "M/camera_poses.csv", "p0,1,2,3,0,0,0,1\nq9,1,2,3,0,0,0,1\n");
  const Scan scan = ReadSource(t / "M", o);
  EXPECT_EQ(scan.panoramas.size(), 1u);
  ASSERT_EQ(scan.notes.size(), 1u);
  EXPECT_NE(scan.notes[0].find("camera_poses.csv:2: no panorama"), std::string::npos);
  WriteFile(t / "M/camera_poses.csv", "q9,1,2,3,0,0,0,1\n");
  e = ErrorOf([&] { ReadSource(t / "M", o); });
  EXPECT_NE(e.find("no pose names a panorama in pano/rgb/"), std::string::npos) << e;
  fs::remove(t / "M/mesh.obj");
  e = ErrorOf([&] { ReadSource(t / "M", o); });
  EXPECT_NE(e.find("mesh.obj: not found"), std::string::npos) << e;
  // An annotation that is not a numpy archive: the helper's line names it.
  WriteFile(t / "M/mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  WriteFile(t / "M/camera_poses.csv", "p0,1,2,3,0,0,0,1\n");
  WriteFile(t / "M/3DSceneGraph_M.npz", "not a zip");
  e = ErrorOf([&] { ReadSource(t / "M", o); });
  EXPECT_NE(e.find("3DSceneGraph_M.npz: not a numpy archive"), std::string::npos) << e;
  EXPECT_EQ(testing::Lines(e), 0u) << e;
}

// The annotation carries what the release's own files do, as its tools/load.py reads it:
// integer ids (np.unique of the face segmentation keys load.py's objects), every object's and
// room's voxel occupancy on the 0.5 m grid, volumes, areas, surface coverage and affordances.
TEST(Gibson, TheAnnotationCarriesVoxelsMeasuresAndAffordances) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t / "s", "gibson", 2, 128));
  const auto r = testing::RunCommand(
      "/usr/bin/python3 -c " +
      ShellQuote("import numpy as np, sys\n"
                 "d = np.load(sys.argv[1], allow_pickle=True)['output'].item()\n"
                 "b = d['building']\n"
                 "assert b['object_inst_segmentation'].dtype.kind == 'i'\n"
                 "ids = [int(i) for i in np.unique(b['object_inst_segmentation']) if i]\n"
                 "assert ids and set(ids) == set(d['object']), (ids, list(d['object']))\n"
                 "occ = b['object_voxel_occupancy'][:, 0]\n"
                 "assert occ.shape[0] == b['voxel_centers'].shape[0]\n"
                 "assert all((occ == i).any() for i in ids)\n"
                 "assert all((b['room_voxel_occupancy'][:, 0] == r).any() for r in d['room'])\n"
                 "o = list(d['object'].values())\n"
                 "assert all(x['volume'] > 0 and x['floor_area'] > 0 and x['surface_coverage'] > 0 "
                 "for x in o)\n"
                 "assert any(x['action_affordance'] for x in o)\n"
                 "assert all(x['volume'] > 0 for x in d['room'].values())\n"
                 "print('ok')\n") +
      " " + ShellQuote(t / "s/Synthville/3DSceneGraph_Synthville.npz"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "ok\n") << r.err;
}

// An annotation is data, never code: a pickle that names os.system is refused, naming what it
// asked for, before it can run; and the helper imports nothing from PYTHONPATH or its folder.
TEST(Gibson, AnAnnotationThatWouldRunCodeIsRefusedBeforeItRuns) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t / "s", "gibson", 2, 128));
  const std::string model = t / "s/Synthville", marker = t / "PWNED";
  // The same structure as the release's, with one object whose pickle calls os.system.
  const auto made = testing::RunCommand(
      "/usr/bin/python3 -c " +
      ShellQuote("import numpy as np, os, sys\n"
                 "class Evil:\n"
                 "    def __reduce__(self): return (os.system, ('touch ' + sys.argv[2],))\n"
                 "a = np.empty((), dtype=object)\n"
                 "a[()] = {'building': {'name': Evil()}, 'room': {}, 'object': {}}\n"
                 "np.savez(sys.argv[1], output=a)\n") +
      " " + ShellQuote(model + "/3DSceneGraph_Synthville.npz") + " " + ShellQuote(marker));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const auto r = RunSg3d("ingest " + ShellQuote(model) + " --format gibson --db " +
                         ShellQuote(t / "x.db"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("3DSceneGraph_Synthville.npz: 'output': refused to load posix.system"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(testing::Lines(r.err), 1u) << r.err;
  EXPECT_FALSE(fs::exists(marker)) << "the pickle ran";
  EXPECT_FALSE(fs::exists(t / "x.db"));
}

TEST(Gibson, TheHelperImportsNothingFromThePythonPath) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t / "s", "gibson", 2, 128));
  // A json.py where Python would look first if it searched PYTHONPATH (the helper imports json).
  fs::create_directories(t / "evil");
  WriteFile(t / "evil/json.py", "open('" + std::string(t / "PWNED") + "', 'w').write('x')\n");
  const auto r = testing::RunCommand("PYTHONPATH=" + ShellQuote(t / "evil") + " " +
                                     ShellQuote(SG3D_BINARY) + " ingest " +
                                     ShellQuote(t / "s/Synthville") + " --format gibson --db " +
                                     ShellQuote(t / "x.db"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(t / "PWNED")) << "the helper imported PYTHONPATH's json.py";
}

TEST(Stanford2d3ds, MaterialNamesAndVocabularies) {
  const Stanford2d3dsLabel l = ParseStanford2d3dsLabel("chair_12_office_3_1");
  EXPECT_TRUE(l.valid);
  EXPECT_EQ(l.cls, "chair");
  EXPECT_EQ(l.instance, "12");
  EXPECT_EQ(l.room_type, "office");
  EXPECT_EQ(l.room, "office_3");
  EXPECT_FALSE(ParseStanford2d3dsLabel("<UNK>_0_<UNK>_0_0").valid);
  EXPECT_FALSE(ParseStanford2d3dsLabel("wall_1").valid);
}

// One area: a 2 × 2 m floor of two triangles in office_1 (a chair and the floor), one pano.
void WriteArea(const std::string& dir, const json& pose) {
  fs::create_directories(dir + "/3d");
  WriteFile(dir + "/3d/semantic.obj",
            "mtllib semantic.mtl\nv 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\n"
            "usemtl chair_1_office_1_1\nf 1 2 3\nusemtl floor_1_office_1_1\nf 1 3 4\n");
  fs::create_directories(dir + "/pano/pose");
  WriteFile(dir + "/pano/pose/camera_abc_office_1_frame_equirectangular_domain_pose.json",
            pose.dump());
  WritePanorama(dir + "/pano/rgb/camera_abc_office_1_frame_equirectangular_domain_rgb.png", 64);
}

TEST(Stanford2d3ds, PoseDirectionIsCheckedAgainstTheCameraLocation) {
  TempDir t;
  // A camera at c = (1, 2, 1.5) looking along world +x, OpenCV axes (y down).
  Eigen::Matrix3d r;  // world from camera: columns are the camera's x, y, z in the world
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(0, 0, -1);
  r.col(2) = Eigen::Vector3d(1, 0, 0);
  const Eigen::Vector3d c(1, 2, 1.5);
  auto rows = [](const Eigen::Matrix3d& m, const Eigen::Vector3d& t) {
    json a = json::array();
    for (int i = 0; i < 3; ++i) a.push_back({m(i, 0), m(i, 1), m(i, 2), t[i]});
    return a;
  };
  const Eigen::Matrix3d rt = r.transpose();
  json pose = {{"camera_rt_matrix", rows(rt, -rt * c)},
               {"camera_location", {c.x(), c.y(), c.z()}},
               {"camera_uuid", "abc"}};
  WriteArea(t / "area_1", pose);
  const SourceOptions o = Options("2d3ds", t / "work");
  Scan scan = ReadSource(t / "area_1", o);
  ASSERT_EQ(scan.panoramas.size(), 1u);
  EXPECT_EQ(scan.panoramas[0].name, "abc");
  EXPECT_TRUE(scan.panoramas[0].world_from_camera.rotation.toRotationMatrix().isApprox(r, 1e-12));
  EXPECT_NE(scan.notes.back().find("world to camera"), std::string::npos);
  // The same pose written camera → world reads the same.
  pose["camera_rt_matrix"] = rows(r, c);
  WriteArea(t / "area_1", pose);
  scan = ReadSource(t / "area_1", o);
  EXPECT_TRUE(scan.panoramas[0].world_from_camera.rotation.toRotationMatrix().isApprox(r, 1e-12));
  EXPECT_NE(scan.notes.back().find("camera to world"), std::string::npos);
  // Per-face truth from the materials: the chair is an object, the floor structure, both faces
  // are office_1's.
  EXPECT_EQ(testing::ReadFile(*scan.truth_objects_file),
            "chair_1_office_1\tchair\nfloor_1_office_1\tfloor\n");
  EXPECT_EQ(testing::ReadFile(*scan.truth_rooms_file),
            "office_1\thome_office\noffice_1\thome_office\n");
  // Neither reading puts the camera at camera_location: refused, naming both distances.
  pose["camera_location"] = {5, 5, 5};
  WriteArea(t / "area_1", pose);
  const std::string e = ErrorOf([&] { ReadSource(t / "area_1", o); });
  EXPECT_NE(e.find("camera_rt_matrix and camera_location disagree"), std::string::npos) << e;
  EXPECT_NE(e.find("_domain_pose.json"), std::string::npos) << e;
}

// The same synthetic building, native and in a dataset's layout, ingested: the same mesh (bit
// for bit), cameras and poses; the layout's annotations give the same truth.
class LayoutRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(LayoutRoundTrip, IngestsAsTheNativeScanDoes) {
  const std::string format = GetParam();
  TempDir t;
  ASSERT_TRUE(SynthLayout(t.path(), format, 2, 256));
  const std::string folder = format == "gibson"  ? t / "Synthville"
                             : format == "2d3ds" ? t / "area_1"
                                                 : t / "synthHouse1";
  const auto a = RunSg3d("ingest " + ShellQuote(t / "native") + " --db " + ShellQuote(t / "n.db"));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = RunSg3d("truth " + ShellQuote(folder) + " --format " + format + " --db " +
                         ShellQuote(t / "l.db"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  auto n = db::Database::Open(t / "n.db", db::Database::Mode::kReadOnly);
  auto l = db::Database::Open(t / "l.db", db::Database::Mode::kReadOnly);
  EXPECT_EQ(db::StoredMeshChecksum(*n), db::StoredMeshChecksum(*l));
  const auto pn = db::ReadPanoramas(*n), pl = db::ReadPanoramas(*l);
  ASSERT_EQ(pn.size(), pl.size());
  for (size_t i = 0; i < pn.size(); ++i) {
    EXPECT_EQ(pn[i].name, pl[i].name);
    EXPECT_LT((pn[i].world_from_camera.position - pl[i].world_from_camera.position).norm(), 1e-9);
    EXPECT_LT(pn[i].world_from_camera.rotation.angularDistance(pl[i].world_from_camera.rotation),
              1e-9);
  }
  // The annotation's objects are the synthetic truth's (those of the dataset's classes).
  auto gt = db::Database::Open(t / "native/gt.db", db::Database::Mode::kReadOnly);
  const std::string classes =
      format != "2d3ds" ? "" : " WHERE class IN ('chair', 'couch', 'dining table')";
  EXPECT_EQ(testing::Int(*gt, "SELECT count(*) FROM object" + classes),
            testing::Int(*l, "SELECT count(*) FROM object"));
  EXPECT_GT(testing::Int(*l, "SELECT count(*) FROM object"), 0);
  std::multiset<std::vector<uint32_t>> truth_sets, layout_sets;
  for (auto& [id, faces] : db::ReadObjectFaces(*l)) layout_sets.insert(faces);
  db::Statement s = gt->Prepare("SELECT id FROM object" + classes);
  std::set<int64_t> kept;
  while (s.Step()) kept.insert(s.Int(0));
  for (auto& [id, faces] : db::ReadObjectFaces(*gt)) {
    if (kept.count(id)) truth_sets.insert(faces);
  }
  EXPECT_EQ(truth_sets, layout_sets);
  // Rooms: the same face sets; categories where the dataset's vocabulary has them.
  std::multiset<std::vector<uint32_t>> truth_rooms, layout_rooms;
  for (auto& [id, faces] : db::ReadRoomFaces(*gt)) truth_rooms.insert(faces);
  for (auto& [id, faces] : db::ReadRoomFaces(*l)) layout_rooms.insert(faces);
  EXPECT_EQ(truth_rooms, layout_rooms);
  if (format != "2d3ds") return;
  // 2D-3D-S labels its structure (wall, floor, ceiling, door, window): sg3d truth keeps it. The
  // layout writer names a room's other faces by their normal, so where that agrees with how
  // the synthetic building was built (floors facing up, ceilings down, walls upright) the
  // classes are the same.
  const Mesh mesh = db::ReadMesh(*l);
  const auto built = db::ReadFaceStructure(*gt, mesh.NumFaces());
  const auto labelled = db::ReadFaceStructure(*l, mesh.NumFaces());
  size_t compared = 0;
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    const double nz = mesh.FaceNormal(f).z();
    const bool oriented = (built[f] == StructureClass::kFloor && nz > 0.9) ||
                          (built[f] == StructureClass::kCeiling && nz < -0.9) ||
                          (built[f] == StructureClass::kWall && std::abs(nz) < 0.1);
    if (!oriented) continue;
    ++compared;
    EXPECT_EQ(labelled[f], built[f]) << "face " << f;
  }
  EXPECT_GT(compared, mesh.NumFaces() / 4);
}

// sg3d convert: the dataset as a native scan folder, which ingests as the dataset does.
TEST(Convert, WritesANativeScanOfTheDataset) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t.path(), "2d3ds", 2, 128));
  const std::string out = t / "converted";
  const auto c =
      RunSg3d("convert " + ShellQuote(t / "area_1") + " --format 2d3ds --out " + ShellQuote(out));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const Scan scan = ReadScan(out);
  EXPECT_EQ(scan.panoramas.size(), ReadScan(t / "native").panoramas.size());
  EXPECT_FALSE(scan.rooms_file.has_value());  // the annotations are truth, not the scan's rooms
  EXPECT_TRUE(fs::exists(out + "/truth_rooms.txt"));
  ASSERT_EQ(RunSg3d("ingest " + ShellQuote(out) + " --db " + ShellQuote(t / "c.db")).exit_code, 0);
  ASSERT_EQ(
      RunSg3d("ingest " + ShellQuote(t / "native") + " --db " + ShellQuote(t / "n.db")).exit_code,
      0);
  auto a = db::Database::Open(t / "c.db", db::Database::Mode::kReadOnly);
  auto b = db::Database::Open(t / "n.db", db::Database::Mode::kReadOnly);
  EXPECT_EQ(db::StoredMeshChecksum(*a), db::StoredMeshChecksum(*b));
  const auto again =
      RunSg3d("convert " + ShellQuote(t / "area_1") + " --format 2d3ds --out " + ShellQuote(out));
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.err.find("exists; convert writes a new folder"), std::string::npos) << again.err;
}

INSTANTIATE_TEST_SUITE_P(Layouts, LayoutRoundTrip,
                         ::testing::Values("gibson", "2d3ds", "matterport"));

// The skyboxes stitched back: the panorama the synthetic building was rendered as, to within
// two resamplings (faces at a quarter of the panorama's width, JPEG at 95).
TEST(Matterport, SkyboxesStitchIntoThePanorama) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t.path(), "matterport", 2, 512));
  const Scan scan = ReadSource(t / "synthHouse1", Options("matterport", t / "work"));
  const Scan native = ReadScan(t / "native");
  ASSERT_EQ(scan.panoramas.size(), native.panoramas.size());
  for (size_t i = 0; i < scan.panoramas.size(); ++i) {
    Image8 a, b;
    ReadColorImage(scan.panoramas[i].path, &a);
    ReadColorImage(native.panoramas[i].path, &b);
    ASSERT_EQ(a.width, b.width);
    ASSERT_EQ(a.height, b.height);
    double diff = 0;
    for (size_t k = 0; k < a.data.size(); ++k) diff += std::abs(int(a.data[k]) - int(b.data[k]));
    EXPECT_LT(diff / a.data.size(), 4.0) << scan.panoramas[i].name;
    // Its pose: skybox 1's orientation, the tripod's centre.
    EXPECT_LT(scan.panoramas[i].world_from_camera.rotation.angularDistance(
                  native.panoramas[i].world_from_camera.rotation),
              1e-9);
  }
  // Stitched once: a second read reuses the panoramas (their files are newer than the faces).
  const auto before = fs::last_write_time(scan.panoramas[0].path);
  ReadSource(t / "synthHouse1", Options("matterport", t / "work"));
  EXPECT_EQ(fs::last_write_time(scan.panoramas[0].path), before);
}

TEST(Zind, PosesFollowTheOfficialSphericalMapping) {
  // A panorama at plan (4, 2), rotation 30°: the official cartesian_to_sphere puts a local
  // point at azimuth atan2(−x, y), so local +y is the centre column and local −x a quarter
  // turn to the right.
  const double mpc = 0.5, scale = 3, rotation = 30;
  const Eigen::Vector2d t(4, 2);
  const Eigen::Vector2d world = mpc * ZindPlanFromWorld(t);
  const Pose pose = ZindCameraPose(rotation, world, 1.5);
  EXPECT_NEAR(pose.rotation.toRotationMatrix().determinant(), 1.0, 1e-12);
  const Eigen::Matrix2d rot = Eigen::Rotation2Dd(rotation * M_PI / 180).toRotationMatrix();
  auto world_of = [&](const Eigen::Vector2d& local) -> Eigen::Vector3d {
    const Eigen::Vector2d w = mpc * ZindPlanFromWorld(scale * rot * local + t);
    return {w.x(), w.y(), 1.5};
  };
  const EquirectangularModel model(2048, 1024);
  auto column = [&](const Eigen::Vector2d& local) {
    const Eigen::Vector3d d = pose.rotation.inverse() * (world_of(local) - pose.position);
    return model.RayToPixel(d).x();
  };
  EXPECT_NEAR(column({0, 2}), 1024, 1e-6);         // straight ahead
  EXPECT_NEAR(column({-2, 0}), 1024 + 512, 1e-6);  // local −x: to the right
  EXPECT_NEAR(column({2, 0}), 1024 - 512, 1e-6);
  EXPECT_NEAR(ZindRotationOf(pose), rotation, 1e-9);
  EXPECT_EQ(ZindRoomCategory("Primary Bathroom"), "bathroom");
  EXPECT_EQ(ZindRoomCategory("walk-in closet"), "closet");
  EXPECT_EQ(ZindRoomCategory("living room"), "living_room");
  EXPECT_EQ(ZindRoomCategory("other"), "");
}

// The mesh built from the layouts: each room's floor is its layout's area, its walls its
// perimeter times its height less its doors.
TEST(Zind, MeshFromLayoutsHasTheRoomsAndTheirDoors) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t.path(), "zind", 3, 256));
  const Scan scan = ReadSource(t / "000", Options("zind", t / "work"));
  const Scan native = ReadScan(t / "native");
  ASSERT_EQ(scan.panoramas.size(), native.panoramas.size());
  for (const ScanCamera& c : scan.panoramas) {
    // The synthetic panoramas' registered poses, levelled (ZInD's panoramas are upright).
    const ScanCamera* n = nullptr;  // the native panorama whose image this one is
    for (const ScanCamera& m : native.panoramas) {
      if (testing::ReadFile(m.path) == testing::ReadFile(c.path)) n = &m;
    }
    ASSERT_NE(n, nullptr) << c.name;
    EXPECT_LT((c.world_from_camera.position - n->world_from_camera.position).norm(), 1e-9);
    EXPECT_LT(c.world_from_camera.rotation.angularDistance(n->world_from_camera.rotation),
              2.5 * M_PI / 180);
  }
  const Mesh mesh = ReadScanMesh(scan);
  const RoomLabels rooms = ReadRoomLabels(*scan.truth_rooms_file, mesh.NumFaces());
  const json plan = json::parse(testing::ReadFile(t / "native/plan.json"));
  ASSERT_EQ(rooms.names.size(), plan["rooms"].size());
  for (size_t r = 0; r < rooms.names.size(); ++r) {
    const json& p = plan["rooms"][r];
    const double w = p["rect"][2].get<double>() - p["rect"][0].get<double>() - 0.1;
    const double d = p["rect"][3].get<double>() - p["rect"][1].get<double>() - 0.1;
    double floor = 0, wall = 0;
    for (size_t f = 0; f < mesh.NumFaces(); ++f) {
      if (rooms.face_room[f] != static_cast<int32_t>(r)) continue;
      const double nz = mesh.FaceNormal(f).z();
      if (nz > 0.9) floor += mesh.FaceArea(f);
      if (std::abs(nz) < 0.1) wall += mesh.FaceArea(f);
    }
    EXPECT_NEAR(floor, w * d, 1e-3) << rooms.names[r];
    const double doors = 0.9 * 2.1 * p["doors"].size();
    EXPECT_NEAR(wall, 2 * (w + d) * 2.7 - doors, 1e-2) << rooms.names[r];
  }
}

// import → truth → build → eval on the ZInD layout: the rooms the layouts draw are found, and
// every camera stands in its own.
TEST(Zind, BuildFindsTheLayoutsRoomsAndPlacesTheCameras) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t.path(), "zind", 3, 256));
  const std::string home = ShellQuote(t / "000");
  ASSERT_EQ(RunSg3d("truth " + home + " --format zind --db " + ShellQuote(t / "gt.db")).exit_code,
            0);
  const auto b = RunSg3d("build " + home + " --format zind --db " + ShellQuote(t / "b.db") +
                         " --frames cube6 --oracle-truth " + ShellQuote(t / "gt.db"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto e = RunSg3d("eval --pred " + ShellQuote(t / "b.db") + " --gt " +
                         ShellQuote(t / "gt.db") + " --json");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const json rooms = json::parse(e.out)["rooms"];
  EXPECT_GT(rooms["mIoU"].get<double>(), 0.95) << rooms;
  EXPECT_EQ(rooms["ground_truth"], 3);
  EXPECT_EQ(rooms["cameras"].get<int>(), rooms["cameras_in_right_room"].get<int>());
  EXPECT_GT(rooms["cameras"].get<int>(), 0);
}

TEST(Zind, BadFilesAreRefusedNamingTheField) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t.path(), "zind", 2, 128));
  const std::string path = t / "000/zind_data.json";
  const json good = json::parse(testing::ReadFile(path));
  const SourceOptions o = Options("zind", t / "work");
  json bad = good;
  bad["merger"]["floor_01"]["complete_room_01"]["partial_room_01"]["pano_1"]
     ["floor_plan_transformation"]
         .erase("scale");
  WriteFile(path, bad.dump());
  std::string e = ErrorOf([&] { ReadSource(t / "000", o); });
  EXPECT_NE(e.find("merger.floor_01.complete_room_01.partial_room_01.pano_1.floor_plan_"
                   "transformation: scale: required field is missing"),
            std::string::npos)
      << e;
  bad = good;
  bad["merger"]["floor_01"]["complete_room_01"]["partial_room_01"]["pano_1"]["layout_complete"]
     ["doors"]
         .erase(0);
  WriteFile(path, bad.dump());
  e = ErrorOf([&] { ReadSource(t / "000", o); });
  EXPECT_NE(e.find("doors: expected triplets [left, right, [bottom, top]]"), std::string::npos)
      << e;
  bad = good;
  bad["scale_meters_per_coordinate"]["floor_01"] = nullptr;
  WriteFile(path, bad.dump());
  e = ErrorOf([&] { ReadSource(t / "000", o); });
  EXPECT_NE(e.find("no room with a scale in metres"), std::string::npos) << e;
  // Rooms within the coordinate limit but far too large for a mesh: refused before the memory
  // goes (a 10 KB file of 1e5 m rooms took 1.6 GB, then std::bad_alloc).
  bad = good;
  bad["merger"]["floor_01"]["complete_room_01"]["partial_room_01"]["pano_1"]["layout_complete"]
     ["vertices"] = json::array({{-50000, -50000}, {50000, -50000}, {50000, 50000}, {-50000, 50000}});
  WriteFile(path, bad.dump());
  e = ErrorOf([&] { ReadSource(t / "000", o); });
  EXPECT_NE(e.find("zind_data.json: the room layouts make over 5000000 mesh faces"),
            std::string::npos)
      << e;
  // An image path must stay in the home's folder: neither '..' nor an absolute path is taken.
  for (const std::string escape : {"../../other/pano_000.jpg", "panos/../../x.jpg", "/etc/x.jpg"}) {
    bad = good;
    bad["merger"]["floor_01"]["complete_room_01"]["partial_room_01"]["pano_1"]["image_path"] =
        escape;
    WriteFile(path, bad.dump());
    e = ErrorOf([&] { ReadSource(t / "000", o); });
    EXPECT_NE(e.find("pano_1: image_path '" + escape + "'"), std::string::npos) << e;
    EXPECT_TRUE(e.find("leaves its folder") != std::string::npos ||
                e.find("is absolute") != std::string::npos)
        << e;
  }
}

TEST(Matterport, BadHouseFilesAreRefusedNamingTheRecord) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t.path(), "matterport", 2, 128));
  const std::string house = t / "synthHouse1/house_segmentations/synthHouse1.house";
  const std::string text = testing::ReadFile(house);
  const SourceOptions o = Options("matterport", t / "work");
  WriteFile(house, text.substr(0, text.size() / 2));
  std::string e = ErrorOf([&] { ReadSource(t / "synthHouse1", o); });
  EXPECT_NE(e.find("synthHouse1.house: "), std::string::npos) << e;
  EXPECT_NE(e.find(": ended before "), std::string::npos) << e;
  std::string bad = text;
  bad.replace(bad.find("\nR "), 3, "\nX ");
  WriteFile(house, bad);
  e = ErrorOf([&] { ReadSource(t / "synthHouse1", o); });
  EXPECT_NE(e.find("region 0: expected 'R', got 'X'"), std::string::npos) << e;
  bad = text;
  bad.replace(0, 9, "ASCII 2.0");
  WriteFile(house, bad);
  e = ErrorOf([&] { ReadSource(t / "synthHouse1", o); });
  EXPECT_NE(e.find(".house version '2.0', expected 1.1"), std::string::npos) << e;
  // A panorama name becomes the stitched panorama's file name: one that would write outside the
  // work folder is refused before anything is stitched.
  bad = text;
  const size_t name = bad.find("\nP  ") + 4;
  bad.replace(name, bad.find(' ', name) - name, "../../../escaped");
  WriteFile(house, bad);
  e = ErrorOf([&] { ReadSource(t / "synthHouse1", o); });
  EXPECT_NE(e.find("panorama 0: the name '../../../escaped' contains a path separator"),
            std::string::npos)
      << e;
  EXPECT_FALSE(fs::exists(t / "escaped.jpg"));
  EXPECT_FALSE(fs::exists(t / "work/escaped.jpg"));
}

// import → build → eval: a build from the Gibson layout scores as the native scan's build does
// (the simulated detector given the same truth), and `sg3d truth` from the layout's
// annotation is a ground truth eval takes.
TEST(LayoutRoundTrip, BuildFromGibsonScoresAsTheNativeBuild) {
  TempDir t;
  ASSERT_TRUE(SynthLayout(t.path(), "gibson", 2, 256));
  const std::string oracle = " --oracle-truth " + ShellQuote(t / "native/gt.db") +
                             " --oracle-distractors " + ShellQuote(t / "native/distractors.json");
  auto n = RunSg3d("build " + ShellQuote(t / "native") + " --db " + ShellQuote(t / "n.db"));
  ASSERT_EQ(n.exit_code, 0) << n.err;
  auto g = RunSg3d("build " + ShellQuote(t / "Synthville") + " --format gibson --db " +
                   ShellQuote(t / "g.db") + oracle);
  ASSERT_EQ(g.exit_code, 0) << g.err;
  // Without a truth the oracle cannot run on a dataset: one clear line.
  auto refused = RunSg3d("build " + ShellQuote(t / "Synthville") + " --format gibson --db " +
                         ShellQuote(t / "x.db"));
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("pass --oracle-truth GT.db"), std::string::npos) << refused.err;
  auto score = [&](const std::string& pred, const std::string& truth) {
    auto r = RunSg3d("eval --pred " + ShellQuote(pred) + " --gt " + ShellQuote(truth) + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    json j = json::parse(r.out);
    j.erase("poses");  // the same poses, through a quaternion round trip: equal to 1e-12
    return j;
  };
  const json native = score(t / "n.db", t / "native/gt.db");
  EXPECT_EQ(score(t / "g.db", t / "native/gt.db"), native);
  EXPECT_GT(native["mesh"]["AP"].get<double>(), 0.3);
  ASSERT_EQ(RunSg3d("truth " + ShellQuote(t / "Synthville") + " --format gibson --db " +
                    ShellQuote(t / "gl.db"))
                .exit_code,
            0);
  // The layout's truth has the same objects; it takes the file's (registered) poses as true,
  // so which faces count as seen, and the scores, differ a little from the synthetic truth's.
  const json from_layout = score(t / "g.db", t / "gl.db");
  EXPECT_EQ(from_layout["mesh"]["ground_truth"], native["mesh"]["ground_truth"]);
  EXPECT_EQ(from_layout["mesh"]["predictions"], native["mesh"]["predictions"]);
  EXPECT_EQ(from_layout["counts"]["exact_cells"], native["counts"]["exact_cells"]);
}

// The posed-image layouts: a synthetic walk through a distorting lens, written as nerfstudio's
// transforms.json and as a COLMAP workspace (binary, then text alone), reads back as the
// native scan does: the mesh bit for bit, every lens exactly, every pose to 1e-9.
TEST(PosedImageLayouts, ReadTheWalkBackAsTheNativeScan) {
  TempDir t;
  for (const std::string format : {"nerfstudio", "colmap", "scannet"}) {
    const std::string out = t / format;
    const bool lens = format != "scannet";  // ScanNet's frames come undistorted
    const auto r = RunSg3d("synth --out " + ShellQuote(out) + " --layout " + format +
                           " --seed 5 --rooms 2 --walk 12 --walk-width 96 --walk-height 72 " +
                           (lens ? "--walk-k1 -0.1 --walk-k2 0.01 " : "") + "--no-panoramas");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Scan native = ReadScan(out + "/native");
    const std::string folder = out + (format == "nerfstudio" ? "/capture"
                                      : format == "colmap"   ? "/workspace"
                                                             : "/scene0000_00");
    // tolerance: 0 for the text and binary layouts (doubles); a .sens holds float32.
    auto compare = [&](const Scan& scan, double tolerance = 0) {
      EXPECT_EQ(scan.format, format);
      const Mesh a = ReadScanMesh(scan), b = ReadScanMesh(native);
      EXPECT_EQ(a.vertices, b.vertices);
      EXPECT_EQ(a.faces, b.faces);
      ASSERT_EQ(scan.images.size(), native.images.size());
      EXPECT_TRUE(scan.panoramas.empty());
      for (size_t i = 0; i < scan.images.size(); ++i) {
        const ScanCamera &x = scan.images[i], &y = native.images[i];
        EXPECT_EQ(x.name, y.name);
        EXPECT_EQ(x.width, y.width);
        EXPECT_EQ(x.height, y.height);
        ASSERT_TRUE(x.intrinsics);
        EXPECT_NEAR(x.intrinsics->fx, y.intrinsics->fx, 1e-6 * tolerance * y.intrinsics->fx);
        EXPECT_NEAR(x.intrinsics->cy, y.intrinsics->cy, 1e-6 * tolerance * y.intrinsics->cy);
        EXPECT_EQ(x.intrinsics->distortion.k1, lens ? -0.1 : 0.0);
        EXPECT_EQ(x.intrinsics->distortion.k2, lens ? 0.01 : 0.0);
        EXPECT_LT((x.world_from_camera.position - y.world_from_camera.position).norm(),
                  1e-9 + tolerance * 1e-5);
        EXPECT_LT(x.world_from_camera.rotation.angularDistance(y.world_from_camera.rotation),
                  1e-9 + tolerance * 1e-6);
      }
    };
    compare(ReadSource(folder, Options(format, t / "work")));
    if (format == "colmap") {
      fs::remove(folder + "/sparse/cameras.bin");
      fs::remove(folder + "/sparse/images.bin");
      compare(ReadSource(folder, Options(format, t / "work")));
    }
    if (format == "scannet") {  // a frame whose tracking was lost: SensReader writes -inf
      WriteFile(folder + "/pose/3.txt",
                "-inf -inf -inf -inf\n-inf -inf -inf -inf\n"
                "-inf -inf -inf -inf\n-inf -inf -inf -inf\n");
      const Scan lost = ReadSource(folder, Options(format, t / "work"));
      EXPECT_EQ(lost.images.size(), 11u);
      bool said = false;  // ingest says so (the other note: the annotation read as truth)
      for (const std::string& n : lost.notes) {
        said = said || n.find("1 frames of scene0000_00 have no pose") != std::string::npos;
      }
      EXPECT_TRUE(said);
      for (const ScanCamera& c : lost.images) EXPECT_NE(c.name, "frame_00003");
      // The scan as ScanNet distributes it: the .sens alone (float32 poses and K); its colour
      // frames come out to the work folder byte for byte, and a second read keeps them.
      for (const char* export_dir : {"color", "pose", "intrinsic", "depth"}) {
        fs::remove_all(folder + "/" + export_dir);
      }
      const Scan sens = ReadSource(folder, Options(format, t / "work"));
      compare(sens, 1);
      EXPECT_EQ(sens.json_path, folder + "/scene0000_00.sens");
      for (size_t i = 0; i < sens.images.size(); ++i) {
        EXPECT_EQ(testing::ReadFile(sens.images[i].path), testing::ReadFile(native.images[i].path));
        // Its zlib depth, inflated into the export's layout: the walk's millimetres exactly.
        ASSERT_FALSE(sens.images[i].depth_path.empty()) << i;
        EXPECT_TRUE(sens.images[i].depth_path.ends_with("/depth/" + std::to_string(i) +
                                                        ".png"))
            << sens.images[i].depth_path;
        const cv::Mat a = cv::imread(sens.images[i].depth_path, cv::IMREAD_UNCHANGED);
        const cv::Mat b = cv::imread(DepthPathOf(native.images[i].path), cv::IMREAD_UNCHANGED);
        ASSERT_EQ(a.type(), CV_16UC1);
        ASSERT_EQ(a.size, b.size);
        EXPECT_EQ(cv::countNonZero(a != b), 0) << i;
      }
      EXPECT_TRUE(fs::exists(fs::path(sens.images[0].depth_path).parent_path().parent_path() /
                             "intrinsic/intrinsic_depth.txt"));
      const auto made = fs::last_write_time(sens.images[0].path);
      const auto depth_made = fs::last_write_time(sens.images[0].depth_path);
      compare(ReadSource(folder, Options(format, t / "work")), 1);
      EXPECT_EQ(fs::last_write_time(sens.images[0].path), made);
      EXPECT_EQ(fs::last_write_time(sens.images[0].depth_path), depth_made);
    }
  }
}

// A .sens whose colour frames are PNG (color_compression_type 1, SensorData.py's 'png'): each
// frame's bytes come out as <i>.png, decoding to the pixels the frame holds. The file is the
// walk's .sens rewritten by a few lines of Python that follow SensorData.py's load().
TEST(PosedImageLayouts, ASensWithPngColourFramesReadsThem) {
  TempDir t;
  ASSERT_EQ(RunSg3d("synth --out " + ShellQuote(t / "s") +
                    " --layout scannet --seed 5 --rooms 1 --walk 3 --walk-width 64 "
                    "--walk-height 48 --no-panoramas")
                .exit_code,
            0);
  const std::string scene = t / "s/scene0000_00";
  fs::remove_all(scene + "/color");
  const std::string rewrite =
      "import io, struct, sys\n"
      "from PIL import Image\n"
      "src = open(sys.argv[1], 'rb').read(); out = bytearray(); at = 0\n"
      "def take(n):\n"
      "    global at; b = src[at:at + n]; at += n; return b\n"
      "out += take(4); n = struct.unpack('<Q', src[at:at + 8])[0]; out += take(8 + n)\n"
      "out += take(4 * 64); out += struct.pack('<i', 1); take(4)\n"
      "out += take(4 + 4 * 4 + 4); frames = struct.unpack('<Q', src[at:at + 8])[0]; out += take(8)\n"
      "for i in range(frames):\n"
      "    head = take(64 + 16); colour, depth = struct.unpack('<QQ', take(16))\n"
      "    png = io.BytesIO(); Image.open(io.BytesIO(take(colour))).save(png, 'PNG')\n"
      "    out += head + struct.pack('<QQ', len(png.getvalue()), depth) + png.getvalue() + take(depth)\n"
      "open(sys.argv[1], 'wb').write(out)\n";
  WriteFile(t / "rewrite.py", rewrite);
  const std::string sens = scene + "/scene0000_00.sens";
  ASSERT_EQ(testing::RunCommand("/usr/bin/python3 " + ShellQuote(t / "rewrite.py") + " " +
                                ShellQuote(sens))
                .exit_code,
            0);
  const Scan scan = ReadSource(scene, Options("scannet", t / "work"));
  const Scan native = ReadScan(t / "s/native");
  ASSERT_EQ(scan.images.size(), 3u);
  for (size_t i = 0; i < scan.images.size(); ++i) {
    EXPECT_TRUE(scan.images[i].path.ends_with("/" + std::to_string(i) + ".png"))
        << scan.images[i].path;
    const cv::Mat png = cv::imread(scan.images[i].path, cv::IMREAD_COLOR);
    const cv::Mat jpeg = cv::imread(native.images[i].path, cv::IMREAD_COLOR);
    ASSERT_FALSE(png.empty());
    ASSERT_EQ(png.size, jpeg.size);
    // PIL's and OpenCV's JPEG decoders may differ by a level here and there; PNG is lossless.
    EXPECT_LE(cv::norm(png, jpeg, cv::NORM_INF), 2.0) << i;
  }
  // The database takes them: ingest reads each image's header as PNG.
  const auto r = RunSg3d("ingest " + ShellQuote(scene) + " --format scannet --db " +
                         ShellQuote(t / "s.db"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// A walk's depth images: millimetres along each camera's z, pixel for pixel what a cast of the
// mesh through the frame's lens from its pose meets (the scan is exact here: no noise, holes or
// fragments), 0 where nothing; ScanNet's layout has them as depth/<i>.png with the colour K,
// nerfstudio's as depth_file_path.
TEST(PosedImageLayouts, TheWalksDepthIsTheMeshsDepth) {
  TempDir t;
  for (const std::string format : {"scannet", "nerfstudio"}) {
    const std::string out = t / format;
    const auto r = RunSg3d("synth --out " + ShellQuote(out) + " --layout " + format +
                           " --seed 5 --rooms 2 --walk 6 --walk-width 96 --walk-height 72 "
                           "--no-panoramas --pose-noise 0 --pose-noise-deg 0 --vertex-noise 0 "
                           "--holes 0 --fragmentation 0");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Scan native = ReadScan(out + "/native");
    const Mesh mesh = ReadScanMesh(native);
    const RaycastScene scene(mesh);
    size_t hit = 0;
    for (size_t i = 0; i < native.images.size(); ++i) {
      const ScanCamera& cam = native.images[i];
      const cv::Mat depth = cv::imread(DepthPathOf(cam.path), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(depth.type(), CV_16UC1) << DepthPathOf(cam.path);
      ASSERT_EQ(depth.cols, cam.width);
      ASSERT_EQ(depth.rows, cam.height);
      const PinholeIntrinsics& k = *cam.intrinsics;
      const PinholeModel lens(cam.width, cam.height, k.fx, k.fy, k.cx, k.cy, k.distortion);
      std::vector<RayHit> hits(static_cast<size_t>(cam.width) * cam.height);
      scene.FirstHitsImage(cam.world_from_camera, lens, hits.data());
      for (int y = 0; y < cam.height; ++y) {
        for (int x = 0; x < cam.width; ++x) {
          const RayHit& h = hits[static_cast<size_t>(y) * cam.width + x];
          const double z =
              h.face == kInvalidFace ? 0.0 : h.t * lens.PixelToRay(x + 0.5, y + 0.5).z();
          hit += h.face != kInvalidFace;
          ASSERT_NEAR(depth.at<uint16_t>(y, x), 1000 * z, 1.0) << cam.name << " " << x << "," << y;
        }
      }
      if (format == "scannet") {
        EXPECT_EQ(testing::ReadFile(out + "/scene0000_00/depth/" + std::to_string(i) + ".png"),
                  testing::ReadFile(DepthPathOf(cam.path)));
      }
    }
    EXPECT_GT(hit, native.images.size() * 96 * 72 / 2);
    if (format == "scannet") {
      const std::string in = out + "/scene0000_00/intrinsic/";
      EXPECT_EQ(testing::ReadFile(in + "intrinsic_depth.txt"),
                testing::ReadFile(in + "intrinsic_color.txt"));
      EXPECT_EQ(testing::ReadFile(in + "extrinsic_depth.txt"),
                "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
    } else {
      const json transforms = json::parse(testing::ReadFile(out + "/capture/transforms.json"));
      for (const json& f : transforms["frames"]) {
        const std::string name = fs::path(f["file_path"].get<std::string>()).stem().string();
        EXPECT_EQ(f["depth_file_path"], "depth/" + name + ".png");
        EXPECT_EQ(testing::ReadFile(out + "/capture/" + f["depth_file_path"].get<std::string>()),
                  testing::ReadFile(out + "/native/frames/" + name + ".depth.png"));
      }
    }
  }
}

// ScanNet's annotation (segGroups over segments over vertices, the label table's nyu40class)
// becomes the truth: the synthetic building's objects with their classes (sofa and table
// through the table, the others by their raw labels) and face sets, one room for the scan.
TEST(PosedImageLayouts, ScannetsAnnotationIsTheSyntheticTruth) {
  TempDir t;
  const auto r = RunSg3d("synth --out " + ShellQuote(t / "s") +
                         " --layout scannet --seed 5 "
                         "--rooms 2 --walk 6 --walk-width 64 --walk-height 48 --no-panoramas");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto b = RunSg3d("truth " + ShellQuote(t / "s/scene0000_00") + " --format scannet --db " +
                         ShellQuote(t / "l.db"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  auto gt = db::Database::Open(t / "s/native/gt.db", db::Database::Mode::kReadOnly);
  auto l = db::Database::Open(t / "l.db", db::Database::Mode::kReadOnly);
  std::multiset<std::pair<std::string, std::vector<uint32_t>>> truth, layout;
  auto collect = [](db::Database& d,
                    std::multiset<std::pair<std::string, std::vector<uint32_t>>>* out) {
    std::map<int64_t, std::string> cls;
    db::Statement s = d.Prepare("SELECT id, class FROM object");
    while (s.Step()) cls[s.Int(0)] = s.Text(1);
    for (auto& [id, faces] : db::ReadObjectFaces(d)) out->insert({cls[id], faces});
  };
  collect(*gt, &truth);
  collect(*l, &layout);
  EXPECT_GT(truth.size(), 5u);
  EXPECT_EQ(truth, layout);
  EXPECT_EQ(testing::Int(*l, "SELECT count(*) FROM room"), 1);
  EXPECT_GT(testing::Int(*l, "SELECT count(*) FROM object WHERE class = 'couch'"), 0);
  // ScanNet's own words for COCO's things, with the label table's columns as ScanNet fills them
  // (nyuClass, nyu40class): its NYU class maps a "water bottle" or a "mug", a few names of
  // ScanNet's are COCO's by their meaning (a stove is COCO's oven), NYU40 the rest. The truth
  // comes out the same.
  const std::map<std::string, std::array<std::string, 3>> words = {
      {"bottle", {"water bottle", "bottle", "otherprop"}},
      {"cup", {"mug", "cup", "otherprop"}},
      {"clock", {"alarm clock", "alarm clock", "otherprop"}},
      {"oven", {"stove", "stove", "otherstructure"}},
      {"potted plant", {"plant", "plant", "otherprop"}},
      {"suitcase", {"luggage", "luggage", "otherprop"}},
      {"bed", {"bunk bed", "bunk bed", "otherfurniture"}},
      {"tv", {"monitor", "monitor", "otherprop"}},
      {"chair", {"office chair", "chair", "chair"}},
      {"vase", {"flowerpot", "vase", "otherprop"}}};
  const std::string aggregation = t / "s/scene0000_00/scene0000_00.aggregation.json";
  json agg = json::parse(testing::ReadFile(aggregation));
  std::string rows = testing::ReadFile(t / "s/scannetv2-labels.combined.tsv");
  std::set<std::string> renamed;
  for (json& g : agg["segGroups"]) {
    auto w = words.find(g["label"].get<std::string>());
    if (w == words.end()) continue;
    g["label"] = w->second[0];
    if (renamed.insert(w->first).second) {
      rows += "9" + std::to_string(renamed.size()) + "\t" + w->second[0] + "\t" + w->second[0] +
              "\t1\t40\t7\t" + w->second[1] + "\t" + w->second[2] + "\t\t\t\t\t\t\t\t\t\n";
    }
  }
  EXPECT_GE(renamed.size(), 3u);
  WriteFile(aggregation, agg.dump());
  WriteFile(t / "s/scannetv2-labels.combined.tsv", rows);
  ASSERT_EQ(RunSg3d("truth " + ShellQuote(t / "s/scene0000_00") + " --format scannet --db " +
                    ShellQuote(t / "w.db"))
                .exit_code,
            0);
  auto w = db::Database::Open(t / "w.db", db::Database::Mode::kReadOnly);
  std::multiset<std::pair<std::string, std::vector<uint32_t>>> worded;
  collect(*w, &worded);
  EXPECT_EQ(truth, worded);
  // Without the label table the annotation is refused, naming what it needs.
  fs::remove(t / "s/scannetv2-labels.combined.tsv");
  EXPECT_NE(ErrorOf([&] {
              ReadSource(t / "s/scene0000_00", Options("scannet", t / "work"));
            }).find("needs scannetv2-labels.combined.tsv"),
            std::string::npos);
}

// What the posed-image readers refuse, each naming the file and the field or line.
TEST(PosedImageLayouts, RefuseWhatTheyCannotReadNamingTheField) {
  TempDir t;
  // A two-frame walk in `layout`, written to t/<out>.
  auto walk = [&](const std::string& out, const std::string& layout) {
    return RunSg3d("synth --out " + ShellQuote(t / out) + " --layout " + layout +
                   " --seed 5 --rooms 1 --walk 2 --walk-width 64 --walk-height 48 "
                   "--no-panoramas")
        .exit_code;
  };
  ASSERT_EQ(walk("n", "nerfstudio"), 0);
  ASSERT_EQ(walk("c", "colmap"), 0);
  const std::string capture = t / "n/capture", transforms = capture + "/transforms.json";
  const json good = json::parse(testing::ReadFile(transforms));
  auto nerfstudio = [&](const std::function<void(json*)>& change) {
    json j = good;
    change(&j);
    WriteFile(transforms, j.dump());
    return ErrorOf([&] { ReadSource(capture, Options("nerfstudio", t / "work")); });
  };
  EXPECT_NE(nerfstudio([](json* j) {
              (*j)["camera_model"] = "OPENCV_FISHEYE";
            }).find("transforms.json: camera_model: 'OPENCV_FISHEYE' is not read"),
            std::string::npos);
  EXPECT_NE(nerfstudio([](json* j) { (*j)["k4"] = 0.1; }).find("frames[0].k4: a fisheye term"),
            std::string::npos);
  EXPECT_NE(nerfstudio([](json* j) { (*j)["k1"] = -30; }).find("folds over"), std::string::npos);
  EXPECT_NE(nerfstudio([](json* j) { j->erase("fl_x"); }).find("frames[0].fl_x: required"),
            std::string::npos);
  EXPECT_NE(nerfstudio([](json* j) {
              (*j)["frames"][0]["transform_matrix"][0][0] = 2.0;
            }).find("frames[0].transform_matrix: the rotation block is not a rotation"),
            std::string::npos);
  EXPECT_NE(nerfstudio([](json* j) {
              (*j)["frames"][1]["file_path"] = "x/frame_00000.jpg";
            }).find("frames[1].file_path"),
            std::string::npos);

  const std::string workspace = t / "c/workspace", images = workspace + "/sparse/images.txt";
  fs::remove(workspace + "/sparse/cameras.bin");
  fs::remove(workspace + "/sparse/images.bin");
  const std::string images_good = testing::ReadFile(images);
  const std::string cameras = workspace + "/sparse/cameras.txt";
  const std::string cameras_good = testing::ReadFile(cameras);
  auto colmap = [&] {
    return ErrorOf([&] { ReadSource(workspace, Options("colmap", t / "work")); });
  };
  WriteFile(images, std::regex_replace(images_good, std::regex("frame_00001.jpg"), "../../x.jpg"));
  EXPECT_NE(colmap().find("images.txt:6: NAME '../../x.jpg' is not a path inside"),
            std::string::npos)
      << colmap();
  WriteFile(images, images_good);
  WriteFile(cameras, std::regex_replace(cameras_good, std::regex("OPENCV"), "OPENCV_FISHEYE"));
  EXPECT_NE(colmap().find("cameras.txt:3: camera model OPENCV_FISHEYE is not read"),
            std::string::npos)
      << colmap();
  WriteFile(cameras, std::regex_replace(cameras_good, std::regex(" OPENCV 64 48 .*\n"),
                                        " OPENCV 64 48 1 2\n"));
  EXPECT_NE(colmap().find("OPENCV needs 8 parameters"), std::string::npos) << colmap();

  // A .sens: its version, a frame cut short, a count of frames it cannot hold.
  ASSERT_EQ(walk("s", "scannet"), 0);
  const std::string scene = t / "s/scene0000_00", sens = scene + "/scene0000_00.sens";
  fs::remove_all(scene + "/color");
  const std::string sens_good = testing::ReadFile(sens);
  auto scannet = [&](const std::string& bytes) {
    WriteFile(sens, bytes);
    return ErrorOf([&] { ReadSource(scene, Options("scannet", t / "work2")); });
  };
  std::string bad = sens_good;
  bad[0] = 3;
  EXPECT_NE(scannet(bad).find("scene0000_00.sens: version: expected 4 (SensorData's), got 3"),
            std::string::npos);
  EXPECT_NE(scannet(sens_good.substr(0, sens_good.size() - 10)).find("depth_data at byte"),
            std::string::npos)
      << scannet(sens_good.substr(0, sens_good.size() - 10));
  bad = sens_good;
  const size_t frames_at = 4 + 8 + 10 + 4 * 64 + 2 * 4 + 4 * 4 + 4;  // num_frames' offset
  bad[frames_at + 6] = 1;
  EXPECT_NE(scannet(bad).find("num_frames: "), std::string::npos) << scannet(bad);
  bad = sens_good;
  bad[4 + 8 + 10 + 4 * 64] = 0;  // color_compression_type 0: raw
  EXPECT_NE(scannet(bad).find("color_compression_type: expected 2 (jpeg) or 1 (png), got 0"),
            std::string::npos);
  // Depth that does not decode (zlib bytes read as raw) costs the frames their depth, not the
  // scan: no stage needs it; the reader says so.
  bad = sens_good;
  bad[4 + 8 + 10 + 4 * 64 + 4] = 0;  // depth_compression_type 0: raw_ushort
  WriteFile(sens, bad);
  const Scan undecoded = ReadSource(scene, Options("scannet", t / "work3"));
  EXPECT_EQ(undecoded.images.size(), 2u);
  for (const ScanCamera& c : undecoded.images) EXPECT_TRUE(c.depth_path.empty()) << c.depth_path;
  bool said = false;
  for (const std::string& n : undecoded.notes) {
    said = said || n.find(
                       "2 frames' depth_data did not decode as 64x48 raw_ushort depth; not "
                       "kept") != std::string::npos;
  }
  EXPECT_TRUE(said);
}

}  // namespace
}  // namespace sg3d
