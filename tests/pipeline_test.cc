#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

#include "db/database.h"
#include "eval/eval.h"
#include "pipeline/build.h"
#include "synth/synth.h"
#include "tests/test_support.h"
#include "util/error.h"
#include "util/rle.h"

namespace sg3d {
namespace {

using testing::TempDir;

using testing::Int;

// The paper's 225 frames (less the duplicate yaw 180°) at 256 px: small enough for a test.
std::string TestFrames() {
  std::string list;
  for (int fov : {75, 90, 105}) {
    for (int pitch : {-15, 0, 15}) {
      for (int k = 0; k < 24; ++k) {
        if (!list.empty()) list += ',';
        list += std::to_string(-180 + 15 * k) + ":" + std::to_string(pitch) + ":" +
                std::to_string(fov) + ":256";
      }
    }
  }
  return list;
}

// The simulated detector with every error switched off: it reports the truth.
OracleOptions PerfectOracle() {
  OracleOptions q;
  q.min_area_fraction = 0;
  q.miss_base = q.miss_truncation = q.confusion_base = q.confusion_truncation = 0;
  q.score_center_penalty = q.score_truncation_penalty = q.score_noise = 0;
  q.boundary_noise_px = 0;
  q.distractor_rate = 0;
  q.spurious_rate = 0;
  return q;
}

class Pipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    SynthOptions o;
    o.seed = 21;
    o.rooms = 3;
    o.pano_width = 512;
    Synthesize(*dir_ / "scan", o);
  }
  static void TearDownTestSuite() { delete dir_; }

  BuildOptions Options() const {
    BuildOptions o;
    o.ingest.scan_dir = *dir_ / "scan";
    o.frame.frame_set = TestFrames();
    return o;
  }
  static TempDir* dir_;
};
TempDir* Pipeline::dir_ = nullptr;

TEST_F(Pipeline, StagesWriteTheirRowsAndRecordThemselves) {
  auto db = db::Database::Open(*dir_ / "a.db");
  std::vector<std::string> lines;
  RunBuild(*db, Options(), [&](const std::string& l) { lines.push_back(l); });
  EXPECT_EQ(lines.size(), DefaultStages().stages().size());
  const int64_t cameras = Int(*db, "SELECT count(*) FROM camera");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM frame"), cameras * 216);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM detection"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM detection WHERE score < 0.7"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM detection WHERE final_class IS NULL"), 0);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM pano_instance WHERE stage = 'aggregate'"), 0);
  db::Statement s = db->Prepare("SELECT group_concat(stage, ' ') FROM stage_run");
  s.Step();
  EXPECT_EQ(s.Text(0), "ingest frame detect aggregate project rooms attributes relations");
  // The whole graph: floors, rooms, parents, attributes, pairs.
  EXPECT_GE(Int(*db, "SELECT count(*) FROM floor"), 1);
  EXPECT_GE(Int(*db, "SELECT count(*) FROM room WHERE source = 'automatic'"), 1);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room WHERE scene_category IS NULL"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM camera WHERE room_id IS NULL"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE volume IS NULL OR voxel_count IS NULL"), 0);
  const int64_t n = Int(*db, "SELECT count(*) FROM object");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object_pair"), n * (n - 1) / 2);
  // Multi-view consistency: objects with faces, and back-projected instances linked to them.
  EXPECT_GT(Int(*db, "SELECT count(*) FROM object WHERE source = 'automatic'"), 0);
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM object o WHERE NOT EXISTS "
                "(SELECT 1 FROM face_segment f WHERE f.object_id = o.id)"),
            0);
  EXPECT_EQ(Int(*db,
                "SELECT count(*) FROM pano_instance p JOIN object o ON o.id = p.object_id "
                "WHERE p.stage = 'project' AND p.class != o.class"),
            0);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM pano_instance WHERE stage = 'project'"), 0);
  // Masks decode at the frame's size; instances at the panorama's.
  db::Statement d = db->Prepare(
      "SELECT d.mask_rle, f.size FROM detection d JOIN frame f ON f.id = d.frame_id LIMIT 50");
  while (d.Step()) EXPECT_NO_THROW(RleFromString(d.Text(0), d.Int(1), d.Int(1)));
  db::Statement p = db->Prepare(
      "SELECT p.mask_rle, c.width, c.height, p.area FROM pano_instance p "
      "JOIN camera c ON c.id = p.camera_id");
  while (p.Step()) {
    EXPECT_EQ(static_cast<int64_t>(RleFromString(p.Text(0), p.Int(2), p.Int(1)).Area()), p.Int(3));
  }
}

TEST_F(Pipeline, RerunningAStageReplacesItsRowsAndIsDeterministic) {
  auto db = db::Database::Open(*dir_ / "b.db");
  RunBuild(*db, Options(), [](const std::string&) {});
  auto digest = [&] {
    db::Statement s =
        db->Prepare("SELECT count(*), total(score), total(length(mask_rle)) FROM detection");
    s.Step();
    return std::to_string(s.Int(0)) + "/" + std::to_string(s.Double(1)) + "/" +
           std::to_string(s.Double(2));
  };
  const std::string first = digest();
  const int64_t instances =
      Int(*db, "SELECT count(*) FROM pano_instance WHERE stage = 'aggregate'");
  BuildOptions again = Options();
  again.from = "detect";
  RunBuild(*db, again, [](const std::string&) {});
  EXPECT_EQ(digest(), first);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM pano_instance WHERE stage = 'aggregate'"), instances);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM stage_run"), 14);  // 8 + detect..relations
  // The history says what the database holds: the first build's runs from detect on were
  // cleared by the rerun's detect (run 9); ingest and frame still stand.
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM stage_run WHERE cleared_by IS NULL"), 8);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM stage_run WHERE id BETWEEN 3 AND 8 AND cleared_by = 9"),
            6);
  // --until stops early; a later --from finishes the job.
  BuildOptions part = Options();
  part.from = "frame";
  part.until = "frame";
  RunBuild(*db, part, [](const std::string&) {});
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM detection"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM pano_instance WHERE stage != 'ground_truth'"), 0);
  // Nothing stale downstream: the objects made from the old frames are gone too.
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE object_id IS NOT NULL"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM floor"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM voxel"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM room_pair"), 0);
}

// With every error switched off the simulated detector sees the truth, and framing must give it
// back: each sizeable true instance is found with its class and a high IoU.
TEST_F(Pipeline, PerfectOracleReproducesTheTruth) {
  auto db = db::Database::Open(*dir_ / "c.db");
  BuildOptions o = Options();
  o.detect.oracle = PerfectOracle();
  RunBuild(*db, o, [](const std::string&) {});
  auto gt = db::Database::Open(*dir_ / "scan/gt.db", db::Database::Mode::kExisting);
  db::Statement truth = gt->Prepare(
      "SELECT c.name, p.class, p.mask_rle, c.width, c.height FROM pano_instance p "
      "JOIN camera c ON c.id = p.camera_id WHERE p.area > 400");
  db::Statement pred = db->Prepare(
      "SELECT p.mask_rle FROM pano_instance p JOIN camera c ON c.id = p.camera_id "
      "WHERE c.name = ?1 AND p.class = ?2 AND p.stage = 'aggregate'");
  size_t total = 0, found = 0;
  std::string missed;
  while (truth.Step()) {
    ++total;
    const int w = truth.Int(3), h = truth.Int(4);
    const auto t = DecodeMask(RleFromString(truth.Text(2), h, w));
    pred.BindAll(truth.Text(0), truth.Text(1));
    double best = 0;
    while (pred.Step()) {
      const auto p = DecodeMask(RleFromString(pred.Text(0), h, w));
      size_t inter = 0, uni = 0;
      for (size_t i = 0; i < t.size(); ++i) {
        inter += t[i] && p[i];
        uni += t[i] || p[i];
      }
      best = std::max(best, uni ? double(inter) / uni : 0.0);
    }
    if (best > 0.8) {
      ++found;
    } else {
      missed += truth.Text(0) + " " + truth.Text(1) + " IoU " + std::to_string(best) + "; ";
    }
  }
  ASSERT_GT(total, 20u);
  // Touching instances of one class merge in per-class connected components (the paper's
  // method; multi-view consistency separates them in 3D), so not every one comes back.
  EXPECT_GT(static_cast<double>(found) / total, 0.85) << found << " of " << total << ": " << missed;
}

// A stage added through the registry alone: it runs after the others, --from/--until select
// it, an earlier stage's rerun clears what it wrote, its check runs before any stage does,
// and when it throws its transaction leaves nothing behind.
TEST_F(Pipeline, AToyStageJoinsThroughTheRegistryAlone) {
  StageRegistry stages = DefaultStages();
  bool fail = false;
  StageEntry toy;
  toy.name = "toy";
  toy.summary = "one row per object";
  toy.clear_sql = "CREATE TABLE IF NOT EXISTS toy (object_id INTEGER); DELETE FROM toy;";
  toy.check = [&](const BuildOptions&) {
    if (fail) Fail("toy: refused");
  };
  toy.run = [](db::StageScope& scope, const BuildOptions&) {
    scope.ClearOutputs();
    scope.db().Exec("INSERT INTO toy SELECT id FROM object");
    const int64_t n = Int(scope.db(), "SELECT count(*) FROM toy");
    scope.Commit("{}", n, std::to_string(n) + " rows");
    return "toy: " + std::to_string(n) + " rows";
  };
  stages.Add(toy);
  EXPECT_THROW(stages.Add(toy), InternalError);  // one name, once

  auto db = db::Database::Open(*dir_ / "toy.db");
  std::vector<std::string> lines;
  RunBuild(
      *db, Options(), [&](const std::string& l) { lines.push_back(l); }, stages);
  ASSERT_EQ(lines.size(), 9u);
  const int64_t objects = Int(*db, "SELECT count(*) FROM object");
  ASSERT_GT(objects, 0);
  EXPECT_EQ(lines.back(), "toy: " + std::to_string(objects) + " rows");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM toy"), objects);
  // Rerunning an earlier stage clears the toy's rows; --from toy --until toy makes them again.
  BuildOptions relations = Options();
  relations.from = relations.until = "relations";
  RunBuild(
      *db, relations, [](const std::string&) {}, stages);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM toy"), 0);
  BuildOptions only = Options();
  only.from = only.until = "toy";
  RunBuild(
      *db, only, [](const std::string&) {}, stages);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM toy"), objects);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM stage_run WHERE stage = 'toy'"), 2);
  // Its check runs before the first selected stage does: nothing is cleared.
  fail = true;
  BuildOptions from_rooms = Options();
  from_rooms.from = "rooms";
  EXPECT_THROW(RunBuild(
                   *db, from_rooms, [](const std::string&) {}, stages),
               Error);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM toy"), objects);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM room"), 0);
  // The default registry knows no toy.
  EXPECT_THROW(only.Check(), Error);
}

TEST_F(Pipeline, BadOptionsAndMissingGroundTruth) {
  BuildOptions o = Options();
  o.from = "polish";
  EXPECT_THROW(o.Check(), Error);
  o = Options();
  o.detect.detector = "yolo";
  EXPECT_THROW(o.Check(), Error);
  o = Options();
  o.frame.frame_set = "cube7";
  EXPECT_THROW(o.Check(), Error);
  // A database whose scan has no ground truth cannot use the simulated detector.
  auto db = db::Database::Open(*dir_ / "d.db");
  RunBuild(*db, Options(), [](const std::string&) {});
  db->Exec("UPDATE building SET source_path = '/nonexistent'");
  BuildOptions detect = Options();
  detect.from = "detect";
  const int64_t before = Int(*db, "SELECT count(*) FROM detection");
  EXPECT_THROW(RunBuild(*db, detect, [](const std::string&) {}), Error);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM detection"), before);  // untouched
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// The perfect oracle through multi-view consistency: the true objects come back in 3D, each
// as an object of its class made of its own faces (pure: nothing of its neighbours).
TEST_F(Pipeline, PerfectOracleObjectsMatchTheTrueObjects) {
  auto db = db::Database::Open(*dir_ / "e.db");
  BuildOptions o = Options();
  o.detect.oracle = PerfectOracle();
  RunBuild(*db, o, [](const std::string&) {});
  db->Exec("ATTACH DATABASE '" + (*dir_ / "scan/gt.db") + "' AS gt");
  // For each true object found: the predicted object holding most of its faces has its class
  // and is (almost) only made of them. (Coverage cannot be asked of hidden faces: bottoms and
  // backs against walls are seen by no camera.)
  db::Statement s = db->Prepare(
      "WITH pairs AS (SELECT g.object_id AS t, f.object_id AS p, count(*) AS n "
      "  FROM gt.face_segment g JOIN face_segment f ON f.face_id = g.face_id "
      "  WHERE g.object_id IS NOT NULL AND f.object_id IS NOT NULL GROUP BY 1, 2), "
      "best AS (SELECT t, p, max(n) AS n FROM pairs GROUP BY t) "
      "SELECT count(*), sum(o.class = go.class), "
      "  sum(b.n >= 0.9 * (SELECT count(*) FROM face_segment WHERE object_id = b.p)) "
      "FROM best b JOIN object o ON o.id = b.p JOIN gt.object go ON go.id = b.t");
  ASSERT_TRUE(s.Step());
  const int64_t found = s.Int(0);
  EXPECT_GE(found, 12);
  EXPECT_EQ(s.Int(1), found);                             // every class right
  EXPECT_GE(static_cast<double>(s.Int(2)) / found, 0.9);  // pure objects
}

// A detector that finds nothing: every stage still runs and completes with zero rows of its
// kind (zero objects), rooms and attributes included; the project stage still refuses to run
// before aggregate has.
TEST_F(Pipeline, NothingDetectedStillBuildsTheRooms) {
  const std::string empty = *dir_ / "empty.json";
  std::ofstream(empty) << "[]\n";
  auto db = db::Database::Open(*dir_ / "n.db");
  BuildOptions o = Options();
  o.detect.detector = "import:" + empty;
  RunBuild(*db, o, [](const std::string&) {});
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM detection"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object"), 0);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM room"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(DISTINCT stage) FROM stage_run WHERE cleared_by IS NULL"), 8);
  // The walls, floors and ceilings need no detection. A rerun of the project stage replaces its
  // own rows and keeps another source's (here a face said by hand to be a door).
  const int64_t structure = Int(*db, "SELECT count(*) FROM face_structure WHERE source = 'automatic'");
  EXPECT_EQ(Int(*db, "SELECT count(DISTINCT class) FROM face_structure"), 3);
  EXPECT_GT(structure, 0);
  db->Exec("UPDATE face_structure SET class = 'door', source = 'ground_truth' WHERE face_id = "
           "(SELECT min(face_id) FROM face_structure)");
  BuildOptions rerun = o;
  rerun.from = "project";
  rerun.until = "project";
  RunBuild(*db, rerun, [](const std::string&) {});
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_structure WHERE source = 'automatic'"),
            structure - 1);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_structure WHERE class = 'door'"), 1);
  auto fresh = db::Database::Open(*dir_ / "n2.db");
  BuildOptions until = Options();
  until.until = "frame";
  RunBuild(*fresh, until, [](const std::string&) {});
  BuildOptions project = Options();
  project.from = "project";
  EXPECT_THROW(RunBuild(*fresh, project, [](const std::string&) {}), Error);
}

// With the default (noisy) oracle and registration error: every panorama's pose is refined and
// stored beside the registered one, every object says how many panoramas support it, and the
// back-projected instances are exactly what the query layer shows for that panorama (it
// projects from the refined pose too): 2D and 3D labels agree.
TEST_F(Pipeline, RefinedPosesAndBackProjectionAgreeWithTheQueryLayer) {
  const std::string path = *dir_ / "r.db";
  {
    auto db = db::Database::Open(path);
    RunBuild(*db, Options(), [](const std::string&) {});
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM camera_pose_refined"),
              Int(*db, "SELECT count(*) FROM camera WHERE projection = 'equirectangular'"));
    EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE views IS NULL OR views < 1"), 0);
    EXPECT_GT(Int(*db, "SELECT count(*) FROM camera_pose_refined WHERE rotation_deg > 0"), 0);
    EXPECT_EQ(Int(*db,
                  "SELECT count(*) FROM camera_pose_refined "
                  "WHERE agreement_after < agreement_before OR rotation_deg > 2"),
              0);
    // sg3d eval measures both poses against the true ones (σ 0.5° per axis in the scan).
    auto gt = db::Database::Open(*dir_ / "scan/gt.db", db::Database::Mode::kReadOnly);
    const EvalReport e = Evaluate(*gt, *db, {});
    ASSERT_TRUE(e.poses);
    EXPECT_EQ(static_cast<int64_t>(e.poses->cameras),
              Int(*db, "SELECT count(*) FROM camera_pose_refined"));
    EXPECT_GT(e.poses->registered_deg, 0.1);
    EXPECT_LT(e.poses->registered_deg, 2.0);
    EXPECT_LT(e.poses->refined_deg, 2.5);
    ASSERT_TRUE(e.counts);
    EXPECT_GT(*e.counts->f1, 0.5);
  }
  const auto r = testing::RunSg3d(
      "sql " + path +
      " \"SELECT count(*) || ' ' || sum(mask_rle = amodal_mask(camera_id, object_id, 'visible'))"
      " FROM pano_instance WHERE stage = 'project'\"");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out.substr(r.out.find_first_of("0123456789")));
  int64_t total = 0, equal = 0;
  in >> total >> equal;
  EXPECT_GT(total, 20);
  EXPECT_EQ(equal, total) << r.out;
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// Options both ways: every field of every stage's options, set away from its default, comes back
// from FromJson(ToJson()) (a rerun after an edit reads the recorded options through FromJson).
#define SG3D_EXPECT_SAME(field) EXPECT_EQ(back.field, o.field) << #field

TEST(OptionsJson, EveryStageOptionRoundTrips) {
  {
    IngestOptions o;
    o.source.format = "zind", o.source.building = "home", o.source.quaternion_tolerance = 0.01;
    o.check_images = false, o.annotated_rooms = true;
    const IngestOptions back = IngestOptions::FromJson(o.ToJson());
    SG3D_EXPECT_SAME(source.format);
    SG3D_EXPECT_SAME(source.building);
    SG3D_EXPECT_SAME(source.quaternion_tolerance);
    SG3D_EXPECT_SAME(check_images);
    SG3D_EXPECT_SAME(annotated_rooms);
  }
  {
    FrameOptions o;
    o.frame_set = "cube6";
    const FrameOptions back = FrameOptions::FromJson(o.ToJson());
    SG3D_EXPECT_SAME(frame_set);
  }
  {  // Each detector's own default threshold, recorded as the one in force.
    DetectOptions o;
    EXPECT_DOUBLE_EQ(o.Threshold(), 0.7);
    o.detector = "centernet";
    EXPECT_DOUBLE_EQ(o.Threshold(), 0.3);
    EXPECT_DOUBLE_EQ(*DetectOptions::FromJson(o.ToJson()).score_threshold, 0.3);
    o.score_threshold = 0.45;
    EXPECT_DOUBLE_EQ(o.Threshold(), 0.45);
  }
  for (const std::string detector : {"oracle", "centernet"}) {
    DetectOptions o;
    o.detector = detector, o.score_threshold = 0.33;
    o.oracle_truth = "/t/gt.db", o.oracle_distractors = "/t/d.txt";
    OracleOptions& r = o.oracle;
    r.seed = 7, r.min_area_fraction = 0.1, r.miss_base = 0.2, r.miss_truncation = 0.3;
    r.confusion_base = 0.4, r.confusion_truncation = 0.5, r.score_max = 0.6;
    r.score_center_penalty = 0.7, r.score_truncation_penalty = 0.8, r.score_noise = 0.9;
    r.boundary_noise_px = 5, r.distractor_rate = 0.11, r.spurious_rate = 0.12;
    CenterNetOptions& c = o.centernet;
    c.runtime = "opencv", c.input = 384, c.decode_threshold = 0.2, c.bin_fraction = 0.05;
    c.min_half_depth_m = 0.3, c.depth_extent = 0.6, c.geometry_prior = false;
    const DetectOptions back = DetectOptions::FromJson(o.ToJson());
    EXPECT_EQ(back.ToJson(), o.ToJson());
    SG3D_EXPECT_SAME(detector);
    SG3D_EXPECT_SAME(score_threshold);
    if (detector == "oracle") {  // each detector records only its own options
      SG3D_EXPECT_SAME(oracle_truth);
      SG3D_EXPECT_SAME(oracle_distractors);
      SG3D_EXPECT_SAME(oracle.seed);
      SG3D_EXPECT_SAME(oracle.min_area_fraction);
      SG3D_EXPECT_SAME(oracle.miss_base);
      SG3D_EXPECT_SAME(oracle.miss_truncation);
      SG3D_EXPECT_SAME(oracle.confusion_base);
      SG3D_EXPECT_SAME(oracle.confusion_truncation);
      SG3D_EXPECT_SAME(oracle.score_max);
      SG3D_EXPECT_SAME(oracle.score_center_penalty);
      SG3D_EXPECT_SAME(oracle.score_truncation_penalty);
      SG3D_EXPECT_SAME(oracle.score_noise);
      SG3D_EXPECT_SAME(oracle.boundary_noise_px);
      SG3D_EXPECT_SAME(oracle.distractor_rate);
      SG3D_EXPECT_SAME(oracle.spurious_rate);
    } else {
      SG3D_EXPECT_SAME(centernet.runtime);
      SG3D_EXPECT_SAME(centernet.input);
      SG3D_EXPECT_SAME(centernet.decode_threshold);
      SG3D_EXPECT_SAME(centernet.bin_fraction);
      SG3D_EXPECT_SAME(centernet.min_half_depth_m);
      SG3D_EXPECT_SAME(centernet.depth_extent);
      SG3D_EXPECT_SAME(centernet.geometry_prior);
    }
  }
  {
    AggregateOptions o;
    o.aggregation.weighting = "score", o.aggregation.min_instance_fraction = 1e-3;
    o.aggregation.support_frames = 5;
    const AggregateOptions back = AggregateOptions::FromJson(o.ToJson());
    SG3D_EXPECT_SAME(aggregation.weighting);
    SG3D_EXPECT_SAME(aggregation.min_instance_fraction);
    SG3D_EXPECT_SAME(aggregation.support_frames);
  }
  {
    ProjectOptions o;
    MvcOptions& m = o.mvc;
    m.mode = "full", m.weld_tolerance_m = 2e-3, m.bridge_gap_m = 0.07, m.min_object_area_m2 = 0.02;
    m.min_object_score = 0.2, m.min_single_view_frames = 4, m.merge_gap_m = 0.3, m.refine_rounds = 3, m.max_refine_deg = 1.5;
    m.max_refine_m = 0.05, m.min_refine_gain = 0.03, m.registration_sigma_deg = 0.6;
    m.registration_sigma_m = 0.03;
    const ProjectOptions back = ProjectOptions::FromJson(o.ToJson());
    SG3D_EXPECT_SAME(mvc.mode);
    SG3D_EXPECT_SAME(mvc.weld_tolerance_m);
    SG3D_EXPECT_SAME(mvc.bridge_gap_m);
    SG3D_EXPECT_SAME(mvc.min_object_area_m2);
    SG3D_EXPECT_SAME(mvc.min_object_score);
    SG3D_EXPECT_SAME(mvc.min_single_view_frames);
    SG3D_EXPECT_SAME(mvc.merge_gap_m);
    SG3D_EXPECT_SAME(mvc.refine_rounds);
    SG3D_EXPECT_SAME(mvc.max_refine_deg);
    SG3D_EXPECT_SAME(mvc.max_refine_m);
    SG3D_EXPECT_SAME(mvc.min_refine_gain);
    SG3D_EXPECT_SAME(mvc.registration_sigma_deg);
    SG3D_EXPECT_SAME(mvc.registration_sigma_m);
  }
  {
    RoomsOptions o;
    SegmentOptions& s = o.segment;
    s.histogram_bin = 0.04, s.min_floor_share = 0.3, s.min_storey_height = 2.0, s.cell = 0.05;
    s.wall_band_low = 1.2, s.wall_band_high = 1.9, s.wall_band_ceiling_share = 0.6;
    s.passage_width = 0.9, s.min_room_area = 0.4, s.floor_closing = 0.2;
    const RoomsOptions back = RoomsOptions::FromJson(o.ToJson());
    SG3D_EXPECT_SAME(segment.histogram_bin);
    SG3D_EXPECT_SAME(segment.min_floor_share);
    SG3D_EXPECT_SAME(segment.min_storey_height);
    SG3D_EXPECT_SAME(segment.cell);
    SG3D_EXPECT_SAME(segment.wall_band_low);
    SG3D_EXPECT_SAME(segment.wall_band_high);
    SG3D_EXPECT_SAME(segment.wall_band_ceiling_share);
    SG3D_EXPECT_SAME(segment.passage_width);
    SG3D_EXPECT_SAME(segment.min_room_area);
    SG3D_EXPECT_SAME(segment.floor_closing);
  }
  {
    AttributesOptions o;
    o.voxel_size = 0.25;
    const AttributesOptions back = AttributesOptions::FromJson(o.ToJson());
    SG3D_EXPECT_SAME(voxel_size);
  }
  {
    RelationsOptions o;
    o.surface_distance = false;
    const RelationsOptions back = RelationsOptions::FromJson(o.ToJson());
    SG3D_EXPECT_SAME(surface_distance);
  }
  {
    SynthOptions o;
    o.seed = 3, o.floors = 2, o.rooms = 4, o.pano_width = 512, o.max_cameras_per_room = 2;
    o.max_edge = 0.3, o.pose_noise_m = 0.01, o.pose_noise_deg = 0.2, o.vertex_noise_m = 0.002;
    o.fragmentation = 0.01, o.hole_fraction = 0.02, o.mirror = false, o.picture = false;
    o.jpeg_quality = 80;
    const SynthOptions back = SynthOptions::FromJson(o.ToJson());
    SG3D_EXPECT_SAME(seed);
    SG3D_EXPECT_SAME(floors);
    SG3D_EXPECT_SAME(rooms);
    SG3D_EXPECT_SAME(pano_width);
    SG3D_EXPECT_SAME(max_cameras_per_room);
    SG3D_EXPECT_SAME(max_edge);
    SG3D_EXPECT_SAME(pose_noise_m);
    SG3D_EXPECT_SAME(pose_noise_deg);
    SG3D_EXPECT_SAME(vertex_noise_m);
    SG3D_EXPECT_SAME(fragmentation);
    SG3D_EXPECT_SAME(hole_fraction);
    SG3D_EXPECT_SAME(mirror);
    SG3D_EXPECT_SAME(picture);
    SG3D_EXPECT_SAME(jpeg_quality);
  }
  // A mistyped field is refused naming the options and the field; a missing one keeps its
  // default.
  EXPECT_NE(testing::ErrorOf([] { AttributesOptions::FromJson(R"({"voxel_size": "big"})"); })
                .find("attributes options: voxel_size: expected a number, got string"),
            std::string::npos);
  EXPECT_NE(testing::ErrorOf([] { OracleOptions::FromJson(R"({"seed": -1})"); })
                .find("oracle options: seed: expected an integer"),
            std::string::npos);
  EXPECT_EQ(RelationsOptions::FromJson("{}").surface_distance, true);
  EXPECT_NE(testing::ErrorOf([] { FrameOptions::FromJson("not json"); }), "");
}
#undef SG3D_EXPECT_SAME

}  // namespace
}  // namespace sg3d
