// End-to-end: sg3d build, frames export and the import detector through the real binary.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>

#include "db/database.h"
#include "tests/test_support.h"

namespace sg3d {
namespace {

using nlohmann::json;
using testing::ReadFile;
using testing::RunSg3d;
using testing::TempDir;

class BuildCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    scan_ = *dir_ / "scan";
    auto r = RunSg3d("synth --out " + scan_ + " --seed 4 --rooms 2 --pano-width 256");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static int64_t Count(const std::string& db, const std::string& sql) {
    auto d = db::Database::Open(db, db::Database::Mode::kExisting);
    db::Statement s = d->Prepare(sql);
    s.Step();
    return s.Int(0);
  }
  static TempDir* dir_;
  static std::string scan_;
};
TempDir* BuildCli::dir_ = nullptr;
std::string BuildCli::scan_;

TEST_F(BuildCli, BuildsWithTheOracleAndRerunsAStage) {
  const std::string db = *dir_ / "a.db";
  auto r = RunSg3d("build " + scan_ + " --db " + db + " --frames cube6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("simulated"), std::string::npos) << r.out;  // always said
  EXPECT_EQ(Count(db, "SELECT count(*) FROM frame"), 6 * Count(db, "SELECT count(*) FROM camera"));
  EXPECT_GT(Count(db, "SELECT count(*) FROM pano_instance WHERE stage = 'aggregate'"), 0);
  auto again = RunSg3d("build --db " + db + " --from aggregate --until aggregate --weights score");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(Count(db, "SELECT count(*) FROM stage_run WHERE stage = 'aggregate'"), 2);
  auto info = json::parse(RunSg3d("info " + db + " --json").out);
  EXPECT_EQ(info["stages"].back()["parameters"]["weighting"], "score");
  EXPECT_EQ(info["stages"][2]["parameters"]["oracle"]["simulated"], true);
}

// People's verdicts and relabels survive a rerun of the project stage where the object is the
// same thing (the same faces, mostly): the new object takes them; the others stay unjudged.
TEST_F(BuildCli, VerdictsAndRelabelsSurviveARerun) {
  const std::string db = *dir_ / "judged.db";
  ASSERT_EQ(RunSg3d("build " + scan_ + " --db " + db + " --frames cube6").exit_code, 0);
  const int64_t id = Count(db, "SELECT min(id) FROM object WHERE class != 'bench'");
  const int64_t faces =
      Count(db, "SELECT count(*) FROM face_segment WHERE object_id = " + std::to_string(id));
  ASSERT_EQ(RunSg3d("set " + db + " object " + std::to_string(id) + " class bench").exit_code, 0);
  ASSERT_EQ(RunSg3d("set " + db + " object " + std::to_string(id) + " review accepted").exit_code,
            0);
  const int64_t old_max = Count(db, "SELECT max(id) FROM object");
  const int64_t old_changes = Count(db, "SELECT max(id) FROM manual_change");
  auto r = RunSg3d("build --db " + db + " --from project --frames cube6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 people's verdicts or classes carried over"), std::string::npos) << r.out;
  // The new objects are numbered above the old: none shows an old object's history. The carried
  // class is recorded on the new object, signed as carried over.
  EXPECT_GT(Count(db, "SELECT min(id) FROM object"), old_max);
  EXPECT_EQ(Count(db,
                  "SELECT count(*) FROM object o JOIN manual_change m ON m.table_name = 'object' "
                  "AND m.row_id = o.id AND m.id <= " +
                      std::to_string(old_changes)),
            0);
  EXPECT_EQ(Count(db,
                  "SELECT count(*) FROM object o JOIN manual_change m ON m.table_name = 'object' "
                  "AND m.row_id = o.id AND m.column = 'class' AND m.new_value = 'bench' AND "
                  "m.changed_by LIKE '% (carried over)'"),
            1);
  // And again: the class a person set holds over any number of reruns.
  r = RunSg3d("build --db " + db + " --from project --frames cube6");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Count(db, "SELECT count(*) FROM object WHERE review = 'accepted' AND class = 'bench'"),
            1);
  // The new object of those faces: a bench, accepted, with its verdict's time; no other judged.
  EXPECT_EQ(Count(db, "SELECT count(*) FROM object WHERE review IS NOT NULL"), 1);
  EXPECT_EQ(Count(db,
                  "SELECT count(*) FROM object WHERE review = 'accepted' AND class = 'bench' "
                  "AND verified_at IS NOT NULL"),
            1);
  const int64_t now = Count(db, "SELECT id FROM object WHERE review = 'accepted'");
  EXPECT_NEAR(static_cast<double>(Count(db, "SELECT count(*) FROM face_segment WHERE object_id = " +
                                                std::to_string(now))),
              static_cast<double>(faces), 0.5 * faces);
  EXPECT_EQ(
      Count(db, "SELECT count(*) FROM pano_instance WHERE stage = 'project' AND object_id = " +
                    std::to_string(now) + " AND class != 'bench'"),
      0);
}

// The real detector inside the stage: both runtimes store the same detections (masks from the
// mesh), the run records its runtime, and the geometry prior's drops are counted and are the
// difference to a run without it.
TEST(CenterNetBuild, RuntimesAgreeInTheStageAndThePriorCountsItsDrops) {
  TempDir dir;
  const std::string scan = dir / "scan";
  ASSERT_EQ(RunSg3d("synth --out " + scan + " --seed 4 --rooms 2 --pano-width 512").exit_code, 0);
  std::string frames = "--frames ";  // a ring of 12 small frames at pitch 0
  for (int yaw = -180; yaw < 180; yaw += 30) {
    frames += std::to_string(yaw) + ":0:75:320" + (yaw < 150 ? "," : "");
  }
  std::map<std::string, std::vector<std::tuple<std::string, double, double>>> rows;
  std::map<std::string, std::string> summary;
  for (const std::string run : {"xnnpack", "opencv", "noprior"}) {
    const std::string db = dir / ("cn_" + run + ".db");
    const std::string extra =
        run == "noprior" ? " --centernet-prior off" : " --centernet-runtime " + run;
    auto r = RunSg3d("build " + scan + " --db " + db + " --until detect --detector centernet " +
                     "--threshold 0.2 " + frames + extra);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto d = db::Database::Open(db, db::Database::Mode::kReadOnly);
    db::Statement s = d->Prepare(
        "SELECT class, score, bbox_x, mask_rle IS NOT NULL FROM detection ORDER BY frame_id, "
        "score DESC, class");
    while (s.Step()) {
      rows[run].emplace_back(s.Text(0), s.Double(1), s.Double(2));
      EXPECT_EQ(s.Int(3), 1);  // the scan's mesh sees every box
    }
    const json info = json::parse(RunSg3d("info " + db + " --json").out);
    const json& detect = info["stages"].back();
    EXPECT_EQ(detect["parameters"]["centernet"]["runtime"], run == "noprior" ? "xnnpack" : run);
    EXPECT_EQ(detect["parameters"]["centernet"]["geometry_prior"], run != "noprior");
    summary[run] = detect["message"].get<std::string>();
  }
  ASSERT_FALSE(rows["xnnpack"].empty());
  ASSERT_EQ(rows["xnnpack"].size(), rows["opencv"].size());
  for (size_t i = 0; i < rows["xnnpack"].size(); ++i) {
    EXPECT_EQ(std::get<0>(rows["xnnpack"][i]), std::get<0>(rows["opencv"][i]));
    EXPECT_NEAR(std::get<1>(rows["xnnpack"][i]), std::get<1>(rows["opencv"][i]), 1e-5);
    EXPECT_NEAR(std::get<2>(rows["xnnpack"][i]), std::get<2>(rows["opencv"][i]), 0.05);
  }
  // "N boxes dropped by the geometry prior": N is what the run without the prior keeps more.
  const std::string& sum = summary["xnnpack"];
  const size_t at = sum.find(" boxes dropped by the geometry prior");
  ASSERT_NE(at, std::string::npos) << sum;
  const size_t start = sum.rfind(' ', at - 1) + 1;
  const size_t dropped = std::stoul(sum.substr(start, at - start));
  EXPECT_GT(dropped, 0u) << sum;  // 5 here: a bottle and potted plants
  EXPECT_EQ(rows["noprior"].size(), rows["xnnpack"].size() + dropped) << sum;
  EXPECT_EQ(summary["noprior"].find("dropped"), std::string::npos);
}

// A build makes the database's folder; a first build that fails before any stage finished
// leaves no file behind.
TEST_F(BuildCli, MakesTheFolderAndLeavesNothingWhenTheFirstStageFails) {
  const std::string db = *dir_ / "new/folder/a.db";
  auto r = RunSg3d("build " + scan_ + " --db " + db + " --until ingest");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Count(db, "SELECT count(*) FROM stage_run"), 1);
  const std::string broken = *dir_ / "broken";
  std::filesystem::create_directories(broken);
  testing::WriteFile(broken + "/scan.json", "{\"version\": 1}");
  const std::string failed = *dir_ / "other/b.db";
  auto f = RunSg3d("build " + broken + " --db " + failed);
  EXPECT_NE(f.exit_code, 0);
  EXPECT_NE(f.err.find("scan.json"), std::string::npos) << f.err;
  EXPECT_FALSE(std::filesystem::exists(failed));
  EXPECT_FALSE(std::filesystem::exists(failed + "-wal"));
  // An existing database that a failed build reran in stays.
  auto again = RunSg3d("build " + broken + " --db " + db);
  EXPECT_NE(again.exit_code, 0);
  EXPECT_EQ(Count(db, "SELECT count(*) FROM stage_run"), 1);
}

TEST_F(BuildCli, BadOptionsAreOneLine) {
  for (const std::string& args :
       {"build " + scan_ + " --db " + (*dir_ / "b.db") + " --from nope",
        "build " + scan_ + " --db " + (*dir_ / "b.db") + " --frames cube7",
        "build " + scan_ + " --db " + (*dir_ / "b.db") + " --detector yolo",
        "build " + scan_ + " --db " + (*dir_ / "b.db") + " --oracle-miss 1.5",
        "build " + scan_ + " --db " + (*dir_ / "b.db") + " --oracle-spurious 1e9",
        "build " + scan_ + " --db " + (*dir_ / "b.db") + " --refine-rounds 9",
        "build --db " + (*dir_ / "none.db") + " --from detect"}) {
    auto r = RunSg3d(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(testing::Lines(r.err), 1u) << args << ": " << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "none.db"));
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "b.db"));  // nothing ran
}

// sg3d check: with exact poses no camera needs a rotation; one turned by 1.5° about its vertical
// axis is flagged, misaligned by about that much; overlays are written; --camera takes a name.
// Turns a stored camera's registered pose by `deg` degrees about its own vertical (y) axis.
void TurnCamera(const std::string& db, const std::string& name, double deg) {
  auto d = db::Database::Open(db, db::Database::Mode::kExisting);
  db::Statement q = d->Prepare("SELECT qw, qx, qy, qz FROM camera WHERE name = ?1");
  q.BindAll(name);
  ASSERT_TRUE(q.Step()) << name;
  const Eigen::Quaterniond turned =
      Eigen::Quaterniond(q.Double(0), q.Double(1), q.Double(2), q.Double(3)) *
      Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitY()));
  d->Prepare("UPDATE camera SET qw = ?1, qx = ?2, qy = ?3, qz = ?4 WHERE name = ?5")
      .Run(turned.w(), turned.x(), turned.y(), turned.z(), name);
}

TEST(CheckCli, FlagsTheCameraWhosePoseIsOff) {
  TempDir dir;
  ASSERT_EQ(RunSg3d("synth --out " + dir / "s" +
                    " --seed 9 --rooms 3 --pano-width 1024 --pose-noise 0 --pose-noise-deg 0")
                .exit_code,
            0);
  const std::string db = dir / "s.db";
  ASSERT_EQ(RunSg3d("ingest " + dir / "s" + " --db " + db).exit_code, 0);
  TurnCamera(db, "pano_001", 1.5);
  auto r = RunSg3d("check " + db + " --json --out " + dir / "overlays");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json checks = json::parse(r.out);
  ASSERT_GE(checks.size(), 3u);
  for (const auto& c : checks) {
    EXPECT_GT(c["edge_samples"].get<int>(), 1000);
    EXPECT_TRUE(std::filesystem::exists(c["overlay"].get<std::string>()));
    if (c["name"] == "pano_001") {
      EXPECT_TRUE(c["flagged"].get<bool>());
      EXPECT_NEAR(c["misalignment_deg"].get<double>(), 1.5, 0.4) << c.dump();
      EXPECT_LT(c["chamfer_aligned_px"].get<double>(), c["chamfer_px"].get<double>());
    } else {
      EXPECT_FALSE(c["flagged"].get<bool>()) << c.dump();
      EXPECT_LT(c["misalignment_deg"].get<double>(), 0.3) << c.dump();
    }
  }
  r = RunSg3d("check " + db + " --camera pano_001");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 of 1 cameras flagged"), std::string::npos) << r.out;
  r = RunSg3d("check " + db + " --camera nope");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(testing::Lines(r.err), 1u) << r.err;
}

// Posed pinhole images through a distorting lens, exact poses: the check reads near zero on
// each (its lens undone, its edges not wrapped), and finds a 2° turn of one.
TEST(CheckCli, PosedImagesWithExactPosesReadNearZeroAndATurnIsFound) {
  TempDir dir;
  ASSERT_EQ(RunSg3d("synth --out " + dir / "w" +
                    " --seed 9 --rooms 2 --walk 12 --walk-width 480 --walk-height 360 "
                    "--walk-k1 -0.1 --no-panoramas --pose-noise 0 --pose-noise-deg 0")
                .exit_code,
            0);
  const std::string db = dir / "w.db";
  ASSERT_EQ(RunSg3d("ingest " + dir / "w" + " --db " + db).exit_code, 0);
  TurnCamera(db, "frame_00003", 2.0);
  auto r = RunSg3d("check " + db + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json checks = json::parse(r.out);
  ASSERT_EQ(checks.size(), 12u);
  std::vector<double> exact;
  for (const auto& c : checks) {
    if (c["name"] == "frame_00003") {
      EXPECT_TRUE(c["flagged"].get<bool>()) << c.dump();
      EXPECT_NEAR(c["misalignment_deg"].get<double>(), 2.0, 0.6) << c.dump();
    } else {
      exact.push_back(c["misalignment_deg"].get<double>());
    }
  }
  std::sort(exact.begin(), exact.end());
  EXPECT_LT(exact[exact.size() / 2], 0.2);  // median of the exact ones
}

// Posed RGB-D frames: each frame's depth image (beside it, as the synthetic walk and ScanNet's
// export write them) against the mesh cast from its pose. Exact poses and an exact mesh: the
// residual is the depth's millimetre rounding; a frame moved 20 cm along its view is flagged.
TEST(CheckCli, APosedImagesDepthAgreesWithTheMeshAndAMovedFrameIsFlagged) {
  TempDir dir;
  ASSERT_EQ(RunSg3d("synth --out " + dir / "w" +
                    " --seed 5 --rooms 2 --walk 8 --walk-width 160 --walk-height 120 "
                    "--no-panoramas --pose-noise 0 --pose-noise-deg 0 --vertex-noise 0 "
                    "--holes 0 --fragmentation 0")
                .exit_code,
            0);
  const std::string db = dir / "w.db";
  ASSERT_EQ(RunSg3d("ingest " + dir / "w" + " --db " + db).exit_code, 0);
  {
    auto d = db::Database::Open(db, db::Database::Mode::kExisting);
    db::Statement q = d->Prepare("SELECT qw, qx, qy, qz FROM camera WHERE name = 'frame_00003'");
    ASSERT_TRUE(q.Step());
    const Eigen::Vector3d forward =
        Eigen::Quaterniond(q.Double(0), q.Double(1), q.Double(2), q.Double(3)) *
        Eigen::Vector3d::UnitZ();
    d->Prepare(
         "UPDATE camera SET px = px + ?1, py = py + ?2, pz = pz + ?3 "
         "WHERE name = 'frame_00003'")
        .Run(0.2 * forward.x(), 0.2 * forward.y(), 0.2 * forward.z());
  }
  auto r = RunSg3d("check " + db + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json checks = json::parse(r.out);
  ASSERT_EQ(checks.size(), 8u);
  for (const auto& c : checks) {
    EXPECT_GT(c["depth_pixels"].get<int>(), 5000) << c.dump();
    EXPECT_TRUE(c["depth_image"].get<std::string>().ends_with(".depth.png")) << c.dump();
    if (c["name"] == "frame_00003") {
      EXPECT_TRUE(c["flagged"].get<bool>()) << c.dump();
      EXPECT_GT(c["depth_median_m"].get<double>(), 0.1) << c.dump();
    } else {
      EXPECT_LT(c["depth_median_m"].get<double>(), 0.002) << c.dump();
      EXPECT_GT(c["depth_within_5cm"].get<double>(), 0.99) << c.dump();
    }
  }
  r = RunSg3d("check " + db + " --camera frame_00003");
  EXPECT_NE(r.out.find("FLAGGED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("within 5 cm"), std::string::npos) << r.out;
  // A depth image of another shape (its own lens) is not compared, and the check says so; one
  // that is no image is refused, naming it.
  const std::string depth = checks[0]["depth_image"];
  ASSERT_EQ(testing::RunCommand("/usr/bin/python3 -c \"from PIL import Image; "
                                "Image.new('I;16', (80, 50)).save('" +
                                depth + "')\"")
                .exit_code,
            0);
  r = RunSg3d("check " + db + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)[0]["depth_note"],
            "not compared: 80 × 50, not the image's 160 × 120 nor of its shape, and no "
            "intrinsic/intrinsic_depth.txt");
  EXPECT_EQ(json::parse(r.out)[0]["depth_pixels"], 0);
  testing::WriteFile(depth, "not an image");
  r = RunSg3d("check " + db);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(depth), std::string::npos) << r.err;
}

// nerfstudio's frames[].depth_file_path (an RGB-D phone capture): the reader stores it, and a
// depth image of the colour image's shape at a quarter of its pixels, with no lens of its own,
// is the colour view at another resolution (the lens scaled, as nerfstudio resizes it). A
// native scan's "depth" field names a depth image anywhere in the scan; a missing one is
// refused, naming the field.
TEST(CheckCli, ANerfstudioCapturesDepthIsReadThroughTheScaledLens) {
  TempDir dir;
  ASSERT_EQ(RunSg3d("synth --out " + dir / "s" + " --layout nerfstudio" +
                    " --seed 5 --rooms 2 --walk 4 --walk-width 160 --walk-height 120 "
                    "--no-panoramas --pose-noise 0 --pose-noise-deg 0 --vertex-noise 0 "
                    "--holes 0 --fragmentation 0")
                .exit_code,
            0);
  std::string capture;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir / "s")) {
    if (e.path().filename() == "transforms.json") capture = e.path().parent_path();
  }
  ASSERT_FALSE(capture.empty());
  ASSERT_EQ(testing::RunCommand(
                "/usr/bin/python3 -c \"import json, numpy as np; from PIL import Image\n"
                "t = json.load(open('" + capture + "/transforms.json'))\n"
                "assert all('depth_file_path' in f for f in t['frames'])\n"
                "for f in t['frames']:\n"
                "    p = '" + capture + "/' + f['depth_file_path']\n"
                "    Image.fromarray(np.array(Image.open(p))[::2, ::2]).save(p)\"")
                .exit_code,
            0);
  const std::string db = dir / "n.db";
  auto r = RunSg3d("ingest " + capture + " --db " + db + " --format nerfstudio");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunSg3d("sql " + db +
              " \"SELECT count(*) AS n FROM camera WHERE depth_path LIKE '%.png'\" --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)[0]["n"], 4);
  r = RunSg3d("check " + db + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& c : json::parse(r.out)) {
    EXPECT_EQ(c["depth_note"], "through the image's lens scaled to 80 × 60") << c.dump();
    EXPECT_GT(c["depth_pixels"].get<int>(), 2000) << c.dump();  // of 80 × 60
    // Every other pixel: each sample sits half a colour pixel off its half-size pixel's centre.
    EXPECT_LT(c["depth_median_m"].get<double>(), 0.01) << c.dump();
    EXPECT_GT(c["depth_within_5cm"].get<double>(), 0.95) << c.dump();
  }
  // A frame's depth_file_path that names nothing: refused, naming the frame and the field.
  {
    std::ifstream in(capture + "/transforms.json");
    json t = json::parse(in);
    t["frames"][1]["depth_file_path"] = "depth/missing.png";
    std::ofstream(capture + "/transforms.json") << t.dump(1);
  }
  r = RunSg3d("ingest " + capture + " --db " + dir / "m.db" + " --format nerfstudio");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("frames[1].depth_file_path"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
  // The native scan: a "depth" field naming a depth image kept elsewhere in the scan.
  ASSERT_EQ(RunSg3d("synth --out " + dir / "w" +
                    " --seed 5 --rooms 2 --walk 2 --walk-width 160 --walk-height 120 "
                    "--no-panoramas --pose-noise 0 --pose-noise-deg 0")
                .exit_code,
            0);
  std::filesystem::create_directories(dir / "w/depth");
  {
    std::ifstream in(dir / "w/scan.json");
    json scan = json::parse(in);
    for (auto& image : scan["images"]) {
      const std::filesystem::path colour = image["file"].get<std::string>();
      const std::string moved = "depth/" + colour.stem().string() + ".png";
      const std::filesystem::path scan_dir = dir / "w";
      std::filesystem::rename(
          scan_dir / colour.parent_path() / (colour.stem().string() + ".depth.png"),
          scan_dir / moved);
      image["depth"] = moved;
    }
    std::ofstream(dir / "w/scan.json") << scan.dump(1);
  }
  ASSERT_EQ(RunSg3d("ingest " + dir / "w" + " --db " + dir / "w.db").exit_code, 0);
  r = RunSg3d("check " + dir / "w.db" + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& c : json::parse(r.out)) {
    EXPECT_NE(c["depth_image"].get<std::string>().find("/depth/frame_"), std::string::npos)
        << c.dump();
    EXPECT_GT(c["depth_within_5cm"].get<double>(), 0.9) << c.dump();
  }
  {
    std::ifstream in(dir / "w/scan.json");
    json scan = json::parse(in);
    scan["images"][0]["depth"] = "depth/none.png";
    std::ofstream(dir / "w/scan.json") << scan.dump(1);
  }
  r = RunSg3d("ingest " + dir / "w" + " --db " + dir / "x.db");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("images[0].depth"), std::string::npos) << r.err;
}

// ScanNet's export: depth/<i>.png beside color/, at another size with its own lens
// (intrinsic/intrinsic_depth.txt, pixel centres on integers): cast through that lens, the
// depth agrees with the mesh as the colour-sized one does.
TEST(CheckCli, ScanNetsDepthOfAnotherSizeIsComparedThroughItsOwnLens) {
  TempDir dir;
  ASSERT_EQ(RunSg3d("synth --out " + dir / "s" + " --layout scannet" +
                    " --seed 5 --rooms 2 --walk 4 --walk-width 160 --walk-height 120 "
                    "--no-panoramas --pose-noise 0 --pose-noise-deg 0 --vertex-noise 0 "
                    "--holes 0 --fragmentation 0")
                .exit_code,
            0);
  std::string scene;
  for (const auto& e : std::filesystem::directory_iterator(dir / "s")) {
    if (e.is_directory() && std::filesystem::exists(e.path() / "depth")) scene = e.path();
  }
  ASSERT_FALSE(scene.empty());
  const std::string db = dir / "s.db";
  auto r = RunSg3d("ingest " + scene + " --db " + db + " --format scannet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Half-size depth (every other pixel) and its K: the colour K halved about pixel centres.
  ASSERT_EQ(testing::RunCommand(
                "/usr/bin/python3 -c \"import glob, numpy as np; from PIL import Image\n"
                "for f in glob.glob('" + scene + "/depth/*.png'):\n"
                "    a = np.array(Image.open(f)); Image.fromarray(a[::2, ::2]).save(f)\n"
                "k = np.loadtxt('" + scene + "/intrinsic/intrinsic_color.txt')\n"
                "k[0, 0] /= 2; k[1, 1] /= 2; k[0, 2] = (k[0, 2] + 0.5) / 2 - 0.5; "
                "k[1, 2] = (k[1, 2] + 0.5) / 2 - 0.5\n"
                "np.savetxt('" + scene + "/intrinsic/intrinsic_depth.txt', k)\"")
                .exit_code,
            0);
  r = RunSg3d("check " + db + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& c : json::parse(r.out)) {
    EXPECT_GT(c["depth_pixels"].get<int>(), 2000) << c.dump();  // of 80 × 60
    // Every other pixel: each sample sits half a colour pixel off its half-size pixel's centre.
    EXPECT_LT(c["depth_median_m"].get<double>(), 0.01) << c.dump();
    EXPECT_GT(c["depth_within_5cm"].get<double>(), 0.95) << c.dump();
  }
}

// A scanner-like scan (synth --mesh depth: vertices on the pixel rays, range noise, the
// panoramas' surfaces overlapping) with exact poses reads 0.000° everywhere, and the same 1.5°
// turn is found. Face normals of such a mesh are noise: the check's creases come from chords.
TEST(CheckCli, ADepthMadeMeshWithExactPosesReadsZero) {
  TempDir dir;
  ASSERT_EQ(RunSg3d("synth --out " + dir / "s" +
                    " --seed 3 --rooms 3 --pano-width 1024 --mesh depth --scan-width 1024 "
                    "--max-cameras-per-room 1 --pose-noise 0 --pose-noise-deg 0")
                .exit_code,
            0);
  const std::string db = dir / "s.db";
  ASSERT_EQ(RunSg3d("ingest " + dir / "s" + " --db " + db).exit_code, 0);
  auto r = RunSg3d("check " + db + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json checks = json::parse(r.out);
  ASSERT_EQ(checks.size(), 3u);
  for (const auto& c : checks) {
    EXPECT_EQ(c["misalignment_deg"].get<double>(), 0.0) << c.dump();
    EXPECT_GT(c["edge_samples"].get<int>(), 1000);
  }
  TurnCamera(db, "pano_001", 1.5);
  r = RunSg3d("check " + db + " --camera pano_001 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  checks = json::parse(r.out);
  EXPECT_NEAR(checks[0]["misalignment_deg"].get<double>(), 1.5, 0.4) << checks.dump();
}

TEST_F(BuildCli, ExportThenImportDetections) {
  const std::string db = *dir_ / "c.db";
  ASSERT_EQ(RunSg3d("build " + scan_ + " --db " + db + " --frames cube6 --until frame").exit_code,
            0);
  const std::string frames = *dir_ / "frames";
  auto e = RunSg3d("frames export " + db + " --out " + frames);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const json index = json::parse(ReadFile(frames + "/index.json"));
  ASSERT_EQ(index["images"].size(), static_cast<size_t>(Count(db, "SELECT count(*) FROM frame")));
  EXPECT_EQ(index["categories"].size(), 80u);
  const json first = index["images"][0];
  EXPECT_TRUE(std::filesystem::exists(frames + "/" + first["file_name"].get<std::string>()));
  EXPECT_EQ(first["width"], 800);
  // Detections made "elsewhere": a polygon by file name, a box by image id, an RLE.
  json results = json::array();
  results.push_back({{"file_name", first["file_name"]},
                     {"category_name", "chair"},
                     {"score", 0.9},
                     {"bbox", {100, 100, 200, 300}},
                     {"segmentation", {{100, 100, 300, 100, 300, 400, 100, 400}}}});
  results.push_back({{"image_id", index["images"][1]["id"]},
                     {"category_id", 72},
                     {"score", 0.8},
                     {"bbox", {300, 300, 100, 100}}});
  results.push_back({{"image_id", index["images"][2]["id"]},
                     {"category_id", 65},
                     {"score", 0.5},
                     {"bbox", {0, 0, 800, 800}},
                     {"segmentation", {{"size", {800, 800}}, {"counts", {0, 640000}}}}});
  testing::WriteFile(*dir_ / "results.json", results.dump());
  auto i =
      RunSg3d("build --db " + db + " --from detect --detector import:" + (*dir_ / "results.json"));
  ASSERT_EQ(i.exit_code, 0) << i.err;
  EXPECT_EQ(Count(db, "SELECT count(*) FROM detection"), 2);  // the 0.5 one is below 0.7
  EXPECT_EQ(Count(db, "SELECT count(*) FROM detection WHERE class = 'tv' AND mask_rle IS NULL"), 1);
  EXPECT_EQ(Count(db, "SELECT count(*) FROM pano_instance WHERE stage = 'aggregate'"), 2);

  // Refused files: one line naming the entry and the field, and nothing changes.
  auto refused = [&](const json& bad, const std::string& needle) {
    testing::WriteFile(*dir_ / "bad.json", bad.dump());
    auto r =
        RunSg3d("build --db " + db + " --from detect --detector import:" + (*dir_ / "bad.json"));
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(testing::Lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_EQ(Count(db, "SELECT count(*) FROM detection"), 2);
  };
  json unknown = results;
  unknown[0]["file_name"] = "no_such_frame.jpg";
  refused(unknown, "[0].file_name: unknown frame 'no_such_frame.jpg'");
  json bad_mask = results;
  bad_mask[2]["segmentation"]["counts"] = "not an rle";
  refused(bad_mask, "[2].segmentation.counts");
  json bad_size = results;
  bad_size[2]["segmentation"]["size"] = {100, 100};
  refused(bad_size, "[2].segmentation.size");
  json bad_class = results;
  bad_class[1]["category_id"] = 12;  // not a COCO id
  refused(bad_class, "[1].category_id");
  refused(json::object(), "expected a JSON array");
  // Numbers that once wrapped (issue 15): a size beyond int, a run beyond uint32, a polygon
  // at 1e300.
  json wrap_size = results;
  wrap_size[2]["segmentation"]["size"] = {4294968096LL, 800};
  refused(wrap_size, "[2].segmentation.size: [4294968096, 800] but the frame is 800x800");
  json wrap_run = results;
  wrap_run[2]["segmentation"]["counts"] = {4294967306LL, 639990};
  refused(wrap_run, "[2].segmentation.counts: counts must be integers in [0, 640000]");
  json far = results;
  far[0]["segmentation"] = {{-1e300, -1e300, 1e300, -1e300, 1e300, 1e300}};
  refused(far, "[0].segmentation: polygon point (-1e+300, -1e+300) is far outside");
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

using testing::RunSg3d;

// Crash safety: a build killed just before a stage commits leaves a database that passes the
// integrity check, holds the stages before it, and resumes --from that stage to the same graph
// as an uninterrupted build.
TEST(CrashSafety, KilledBuildsResumeToTheSameGraph) {
  testing::TempDir dir;
  const std::string scan = dir / "scan";
  ASSERT_EQ(RunSg3d("synth --out " + scan + " --rooms 3 --pano-width 256").exit_code, 0);
  const std::string opts = " --frames cube6";
  ASSERT_EQ(RunSg3d("build " + scan + " --db " + dir / "whole.db" + opts).exit_code, 0);
  auto digest = [](const std::string& db) {
    auto d = db::Database::Open(db, db::Database::Mode::kReadOnly);
    std::string out;
    for (const char* q : {"SELECT count(*), total(score) FROM detection",
                          "SELECT count(*), total(area) FROM pano_instance",
                          "SELECT count(*), total(volume), total(surface_area) FROM object",
                          "SELECT count(*), total(floor_area) FROM room",
                          "SELECT count(*) FROM voxel", "SELECT count(*) FROM object_pair",
                          "SELECT count(*) FROM face_segment WHERE object_id IS NOT NULL"}) {
      db::Statement s = d->Prepare(q);
      s.Step();
      for (int c = 0; c < s.ColumnCount(); ++c) out += s.Text(c) + " ";
    }
    return out;
  };
  const std::string whole = digest(dir / "whole.db");
  for (const char* stage : {"ingest", "detect", "project", "attributes", "relations"}) {
    const std::string db = dir / (std::string(stage) + ".db");
    const auto killed = testing::RunCommand("SG3D_KILL_BEFORE_COMMIT=" + std::string(stage) + " " +
                                            SG3D_BINARY + " build " + scan + " --db " + db + opts +
                                            " > /dev/null 2>&1; echo rc=$?");
    EXPECT_NE(killed.out.find("rc=137"), std::string::npos) << stage << ": " << killed.out;
    auto check = testing::RunCommand("sqlite3 " + db + " 'PRAGMA integrity_check'");
    EXPECT_EQ(check.out, "ok\n") << stage;
    if (std::string(stage) == "ingest") {
      auto d = db::Database::Open(db, db::Database::Mode::kReadOnly);
      EXPECT_EQ(testing::Int(*d, "SELECT count(*) FROM building"), 0);
    }
    const std::string from = std::string(stage) == "ingest" ? scan + " " : "";
    const auto resumed = RunSg3d("build " + from + "--db " + db + " --from " + stage + opts);
    ASSERT_EQ(resumed.exit_code, 0) << stage << ": " << resumed.err;
    EXPECT_EQ(digest(db), whole) << stage;
  }
}

// Readers in the stock shell while a build writes: every read succeeds and sees a committed
// state. WAL lets readers run beside the writer, but a connection that opens or closes holds
// the file for a moment, so a reader needs a busy timeout (docs/LIMITS.md): without one, 4 to 8
// reads in 650 failed with "database is locked".
TEST(CrashSafety, ShellReadersDuringABuildNeverFail) {
  testing::TempDir dir;
  const std::string scan = dir / "scan", db = dir / "b.db";
  ASSERT_EQ(RunSg3d("synth --out " + scan + " --rooms 3 --pano-width 256").exit_code, 0);
  ASSERT_EQ(RunSg3d("build " + scan + " --db " + db + " --until ingest").exit_code, 0);
  const auto r =
      testing::RunCommand(std::string(SG3D_BINARY) + " build --db " + db +
                          " --from frame --frames cube6 > /dev/null 2>&1 & b=$!; fails=0; reads=0; "
                          "while kill -0 $b 2>/dev/null; do reads=$((reads+1)); "
                          "n=$(sqlite3 -cmd '.timeout 5000' " +
                          db +
                          " 'SELECT count(*) FROM stage_run WHERE cleared_by IS NULL') || "
                          "fails=$((fails+1)); [ -n \"$n\" ] || fails=$((fails+1)); done; wait $b; "
                          "echo build=$? reads=$reads fails=$fails");
  EXPECT_NE(r.out.find("build=0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fails=0"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("reads=0 "), std::string::npos) << r.out;
}

// A walk of posed pinhole frames through a lens with barrel distortion, and no panorama at
// all, builds end to end: every image is a frame, the graph counts the building's objects, its
// mesh AP is no worse than the panorama build's of the same building, and the query layer's view of
// each pinhole camera is the project stage's back-projection, pixel for pixel.
TEST(PinholeWalk, BuildsScoresAsThePanoramaBuildAndAgreesWithTheQueryLayer) {
  TempDir dir;
  const std::string walk = dir / "walk", pano = dir / "pano";
  auto Count = [](const std::string& db, const std::string& sql) {
    auto d = db::Database::Open(db, db::Database::Mode::kReadOnly);
    return testing::Int(*d, sql);
  };
  auto r = RunSg3d("synth --out " + walk +
                   " --seed 4 --rooms 2 --walk 80 --walk-width 320 --walk-height 240 "
                   "--walk-k1 -0.12 --walk-k2 0.02 --no-panoramas");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(std::filesystem::exists(walk + "/pano"));
  ASSERT_EQ(RunSg3d("synth --out " + pano + " --seed 4 --rooms 2 --pano-width 512").exit_code, 0);
  for (const std::string& s : {walk, pano}) {
    r = RunSg3d("build " + s + " --db " + s + ".db");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  auto eval = [&](const std::string& s) {
    auto e = RunSg3d("eval --gt " + s + "/gt.db --pred " + s + ".db --json");
    EXPECT_EQ(e.exit_code, 0) << e.err;
    return json::parse(e.out);
  };
  const json w = eval(walk), p = eval(pano);
  EXPECT_GE(w["counts"]["F1"].get<double>(), 0.9);
  // No worse on the mesh than the panoramas (on this small building it is better: 80 frames
  // see more of each object than 3 panoramas of 512 px do).
  EXPECT_GE(w["mesh"]["AP"].get<double>(), p["mesh"]["AP"].get<double>() - 0.05);
  EXPECT_EQ(w["panorama"]["images"], 80);  // scored per image
  // Its frames carry depth (RGB-D): the project stage refines their poses by it. Against the
  // synthetic registration error (σ 0.5° and 2 cm) the refined poses are far nearer the truth.
  EXPECT_LT(w["poses"]["refined_position_m"].get<double>(),
            w["poses"]["registered_position_m"].get<double>() / 4);
  EXPECT_LT(w["poses"]["refined_rotation_deg"].get<double>(),
            w["poses"]["registered_rotation_deg"].get<double>() / 2);
  EXPECT_GT(Count(walk + ".db",
                  "SELECT count(*) FROM stage_run WHERE stage = 'project' AND "
                  "cleared_by IS NULL AND message LIKE '%by their depth%'"),
            0);

  const std::string db = walk + ".db";
  EXPECT_EQ(Count(db,
                  "SELECT count(*) FROM camera WHERE projection = 'pinhole' "
                  "AND k1 = -0.12 AND k2 = 0.02"),
            80);
  EXPECT_EQ(Count(db,
                  "SELECT count(*) FROM frame WHERE frame_set = 'image' AND "
                  "tile_x = 0 AND tile_y = 0 AND tile_width = 320 AND "
                  "tile_height = 240"),
            80);
  // visibility(camera) against the project stage's instances of that camera.
  r = RunSg3d(
      "sql " + db +
      " \"SELECT count(*) AS n, sum(p.area = v.visible_pixels) AS same FROM pano_instance p "
      "JOIN visibility(p.camera_id) v ON v.object_id = p.object_id "
      "WHERE p.stage = 'project' AND p.camera_id % 10 = 0\" --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json agree = json::parse(r.out);
  EXPECT_GT(agree[0]["n"].get<int>(), 10);
  EXPECT_EQ(agree[0]["same"], agree[0]["n"]) << r.out;

  // Each pinhole camera's own image as an export view: its COCO masks are the project
  // stage's instances of that camera, one for one and pixel for pixel.
  r = RunSg3d("export " + db + " --out " + dir / "export" + " --views images --format coco " +
              "--min-visible-pixels 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json coco = json::parse(ReadFile(dir / "export/coco/instances_train.json"));
  EXPECT_EQ(coco["images"].size(), 80u);
  EXPECT_EQ(coco["images"][0]["width"], 320);
  int64_t area = 0;
  for (const json& a : coco["annotations"]) area += a["area"].get<int64_t>();
  EXPECT_EQ(static_cast<int64_t>(coco["annotations"].size()),
            Count(db, "SELECT count(*) FROM pano_instance WHERE stage = 'project'"));
  EXPECT_EQ(area, Count(db, "SELECT sum(area) FROM pano_instance WHERE stage = 'project'"));

  // Crops on a building of pinhole images only: per object, a tile of the image that holds its
  // largest final instance, its box 20 % wider about its centre; the box holds the object, so
  // the tile holds every pixel of it that the image's own view has, through the same rays.
  r = RunSg3d("export " + db + " --out " + dir / "crops" + " --views crops --format coco " +
              "--min-visible-pixels 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json crops = json::parse(ReadFile(dir / "crops/coco/instances_train.json"));
  EXPECT_EQ(
      static_cast<int64_t>(crops["images"].size()),
      Count(db, "SELECT count(DISTINCT object_id) FROM pano_instance WHERE stage = 'project'"));
  std::map<std::string, int64_t> whole_area;  // "<camera>/<object>" → area in the image's view
  for (const json& a : coco["annotations"]) {
    for (const json& im : coco["images"]) {
      if (im["id"] == a["image_id"]) {
        whole_area[im["panorama"].get<std::string>() + "/" +
                   std::to_string(a["object_id"].get<int64_t>())] = a["area"].get<int64_t>();
      }
    }
  }
  for (const json& im : crops["images"]) {
    ASSERT_EQ(im["view"]["kind"], "crop");
    const int x0 = im["view"]["x0"], y0 = im["view"]["y0"];
    const int w = im["width"], h = im["height"];
    EXPECT_TRUE(x0 >= 0 && y0 >= 0 && x0 + w <= 320 && y0 + h <= 240) << im.dump();
    EXPECT_EQ(im["camera"]["intrinsics"]["k1"], -0.12);  // the image's own lens, cropped
    const int64_t object = im["view"]["object"];
    bool found = false;
    for (const json& a : crops["annotations"]) {
      if (a["image_id"] != im["id"] || a["object_id"] != object) continue;
      found = true;
      const std::string key = im["panorama"].get<std::string>() + "/" + std::to_string(object);
      ASSERT_TRUE(whole_area.count(key)) << key;
      EXPECT_EQ(a["area"].get<int64_t>(), whole_area[key]) << key;
    }
    EXPECT_TRUE(found) << im.dump();
  }

  // Every 4th image: the others are neither detected on, nor projected from, nor scored.
  const std::string strided = dir / "strided.db";
  r = RunSg3d("build " + walk + " --db " + strided + " --image-stride 4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Count(strided, "SELECT count(*) FROM frame"), 20);
  EXPECT_EQ(Count(strided,
                  "SELECT count(DISTINCT camera_id) FROM pano_instance "
                  "WHERE camera_id NOT IN (SELECT camera_id FROM frame)"),
            0);
  auto e = RunSg3d("eval --gt " + walk + "/gt.db --pred " + strided + " --json");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(json::parse(e.out)["panorama"]["images"], 20);

  // Chosen by coverage: fewer images than all 80, none the stride left out, and the choice is
  // stored with the stage's options and said in its summary.
  const std::string covered = dir / "covered.db";
  r = RunSg3d("build " + walk + " --db " + covered +
              " --until frame --image-stride 2 --image-coverage 0.3 --image-coverage-views 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const int64_t chosen = Count(covered, "SELECT count(*) FROM frame");
  EXPECT_GT(chosen, 5);
  EXPECT_LT(chosen, 40);  // each of these 40 adds 30 % to what 3 views cover; to 1 view, not
  EXPECT_EQ(Count(covered,
                  "SELECT count(*) FROM frame f JOIN camera c ON c.id = f.camera_id "
                  "WHERE (SELECT count(*) FROM camera d WHERE d.projection = 'pinhole' "
                  "AND d.id < c.id) % 2 = 1"),
            0);
  EXPECT_NE((r.out + r.err).find("of 80 images whole; every 2nd, by coverage (0.3 new, 1 view)"),
            std::string::npos)
      << r.out << r.err;
  EXPECT_EQ(Count(covered,
                  "SELECT count(*) FROM stage_run WHERE stage = 'frame' AND "
                  "json_extract(parameters, '$.image_coverage') = 0.3"),
            1);

  // At most --max-images pass the stride: 80 images under a bound of 30 take every 3rd (27), and
  // the summary says the stride was raised; a larger stride of one's own stands; 0 frames all.
  const std::string bounded = dir / "bounded.db";
  r = RunSg3d("build " + walk + " --db " + bounded + " --until frame --max-images 30");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Count(bounded, "SELECT count(*) FROM frame"), 27);
  EXPECT_NE(
      (r.out + r.err).find("27 of 80 images whole; every 3rd, raised from 1 by --max-images 30)"),
      std::string::npos)
      << r.out << r.err;
  r = RunSg3d("build " + walk + " --db " + bounded +
              " --until frame --max-images 30 --image-stride 4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Count(bounded, "SELECT count(*) FROM frame"), 20);
  EXPECT_EQ((r.out + r.err).find("raised"), std::string::npos) << r.out << r.err;
  r = RunSg3d("build " + walk + " --db " + bounded + " --until frame --max-images 0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Count(bounded, "SELECT count(*) FROM frame"), 80);
  EXPECT_NE(
      RunSg3d("build " + walk + " --db " + bounded + " --until frame --max-images -1").exit_code,
      0);

  // Tiles at the image's own resolution: six 128-px tiles an image, aggregated in place.
  r = RunSg3d("build --db " + dir / "tiles.db" + " " + walk +
              " --until aggregate --image-frames tiles:128");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Count(dir / "tiles.db", "SELECT count(*) FROM frame"), 480);
  EXPECT_GT(Count(dir / "tiles.db", "SELECT count(*) FROM pano_instance WHERE stage = 'aggregate'"),
            80);
}

}  // namespace
}  // namespace sg3d
