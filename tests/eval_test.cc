#include "eval/eval.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "eval/coco_eval.h"
#include "tests/test_support.h"
#include "util/rle.h"

namespace sg3d {
namespace {

// Two true chairs; three predictions: one exact (0.9), one with IoU 7/11 = 0.636 (0.8), one
// on nothing (0.7). Hand-computed (docs/EVALUATION.md):
// at IoU 0.50, 0.55, 0.60 the ranked list is TP TP FP → AP 1;
// at 0.65 … 0.95 it is TP FP FP → precision 1 up to recall 0.5, then nothing: AP 51/101.
// AP = (3 · 1 + 7 · 51/101) / 10, AP50 = 1, AP75 = 51/101, AR = (3 · 1 + 7 · 0.5) / 10.
constexpr double kAp = (3.0 + 7.0 * 51.0 / 101.0) / 10.0;
constexpr double kAp75 = 51.0 / 101.0;
constexpr double kAr = (3.0 + 7.0 * 0.5) / 10.0;

// The thresholds equal numpy's np.linspace bit for bit (values printed by numpy 1.24:
// float(np.linspace(0, 1, 101)[i]).hex()). The naive i / 100 is an ulp low at ten of them.
TEST(CocoEval, ThresholdsEqualNumpysLinspace) {
  const std::vector<double> rec = Linspace(0.0, 1.0, 101);
  ASSERT_EQ(rec.size(), 101u);
  const std::pair<int, double> numpy_rec[] = {
      {35, 0x1.6666666666667p-2}, {41, 0x1.a3d70a3d70a3ep-2}, {47, 0x1.e147ae147ae15p-2},
      {57, 0x1.23d70a3d70a3ep-1}, {69, 0x1.6147ae147ae15p-1}, {70, 0x1.6666666666667p-1},
      {82, 0x1.a3d70a3d70a3ep-1}, {83, 0x1.a8f5c28f5c290p-1}, {94, 0x1.e147ae147ae15p-1},
      {95, 0x1.e666666666667p-1}};
  for (const auto& [i, v] : numpy_rec) {
    EXPECT_EQ(rec[i], v) << i;
    EXPECT_NE(rec[i], i * 1.0 / 100) << i;  // the old formula, one ulp away
  }
  EXPECT_EQ(rec[0], 0.0);
  EXPECT_EQ(rec[100], 1.0);
  const double numpy_iou[] = {0x1.0000000000000p-1, 0x1.199999999999ap-1, 0x1.3333333333333p-1,
                              0x1.4cccccccccccdp-1, 0x1.6666666666666p-1, 0x1.8000000000000p-1,
                              0x1.999999999999ap-1, 0x1.b333333333333p-1, 0x1.cccccccccccccp-1,
                              0x1.e666666666666p-1};
  const std::vector<double> iou = Linspace(0.5, 0.95, 10);
  ASSERT_EQ(iou.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(iou[i], numpy_iou[i]) << i;
}

// Without true instances AP is undefined: n/a in text, null in JSON — not a score of 0.
TEST(EvalReportTest, NoTruthIsNotApplicable) {
  EvalReport r;
  r.stage = "project";
  r.panorama.images = 3;
  r.panorama.dts = 5;
  const std::string text = EvalToText(r);
  EXPECT_NE(text.find("panorama  AP n/a"), std::string::npos) << text;
  EXPECT_NE(text.find("no true instances, 5 predicted"), std::string::npos) << text;
  EXPECT_TRUE(nlohmann::json::parse(EvalToJson(r))["panorama"]["AP"].is_null());
}

TEST(CocoEval, HandComputedCase) {
  EvalImage im;
  im.gts = {{"chair"}, {"chair"}};
  im.dts = {{"chair", 0.9}, {"chair", 0.8}, {"chair", 0.7}};
  const double ious[3][2] = {{1.0, 0.0}, {0.0, 7.0 / 11.0}, {0.0, 0.0}};
  const CocoResult r = EvaluateCoco({im}, [&](size_t, size_t d, size_t g) { return ious[d][g]; });
  EXPECT_NEAR(r.all.ap, kAp, 1e-12);
  EXPECT_NEAR(r.all.ap50, 1.0, 1e-12);
  EXPECT_NEAR(r.all.ap75, kAp75, 1e-12);
  EXPECT_NEAR(r.all.ar, kAr, 1e-12);
}

TEST(CocoEval, PerfectEmptyAndClassesWithoutTruth) {
  EvalImage im;
  im.gts = {{"tv"}, {"bed"}};
  im.dts = {{"tv", 0.5}, {"bed", 0.4}, {"unicorn", 0.99}};  // no truth: not counted
  const CocoResult perfect = EvaluateCoco(
      {im}, [&](size_t, size_t d, size_t g) { return im.dts[d].cls == im.gts[g].cls ? 1.0 : 0.0; });
  EXPECT_DOUBLE_EQ(perfect.all.ap, 1.0);
  EXPECT_DOUBLE_EQ(perfect.all.ar, 1.0);
  EXPECT_EQ(perfect.per_class.size(), 2u);
  im.dts.clear();
  const CocoResult empty = EvaluateCoco({im}, [](size_t, size_t, size_t) { return 0.0; });
  EXPECT_DOUBLE_EQ(empty.all.ap, 0.0);
  EXPECT_DOUBLE_EQ(empty.all.ar, 0.0);
}

TEST(CocoEval, GreedyMatchingTakesTheBestUnmatchedTruth) {
  // One detection overlapping two truths takes the better one; the second detection can still
  // take the other.
  EvalImage im;
  im.gts = {{"cup"}, {"cup"}};
  im.dts = {{"cup", 0.9}, {"cup", 0.8}};
  const double ious[2][2] = {{0.6, 0.9}, {0.0, 0.95}};
  const CocoResult r = EvaluateCoco({im}, [&](size_t, size_t d, size_t g) { return ious[d][g]; });
  // At 0.5: d0 takes g1 (0.9), d1 finds g1 taken and g0 at 0 → FP. Recall 0.5.
  EXPECT_NEAR(r.per_class.at("cup").ap50, 51.0 / 101.0, 1e-12);
}

TEST(RleIoU, MasksOverlap) {
  // The same case as pixels: column 0 (10 px) and column 1 of a 10 × 10 image.
  std::vector<uint8_t> a(100, 0), b(100, 0), c(100, 0);
  for (int y = 0; y < 10; ++y) a[y * 10 + 1] = 1;
  for (int y = 0; y < 7; ++y) b[y * 10 + 1] = 1;
  b[5 * 10 + 7] = 1;  // one pixel elsewhere: 7 ∩, 11 ∪
  const Rle ra = EncodeMask(a.data(), 10, 10), rb = EncodeMask(b.data(), 10, 10);
  EXPECT_NEAR(RleIoU(ra, rb), 7.0 / 11.0, 1e-12);
  EXPECT_NEAR(RleIoU(ra, ra), 1.0, 1e-12);
  EXPECT_NEAR(RleIoU(ra, EncodeMask(c.data(), 10, 10)), 0.0, 1e-12);
}

TEST(FaceSetIoU, AreaWeightedOverlap) {
  // The hand case on faces: truth B = faces 10..19, prediction = 10..16 and 30, all of area 1.
  std::vector<double> area(40, 1.0);
  std::vector<uint32_t> b, p;
  for (uint32_t f = 10; f < 20; ++f) b.push_back(f);
  for (uint32_t f = 10; f < 17; ++f) p.push_back(f);
  p.push_back(30);
  EXPECT_NEAR(FaceSetIoU(p, b, area), 7.0 / 11.0, 1e-12);
  area[30] = 0;  // a face no camera sees weighs nothing
  EXPECT_NEAR(FaceSetIoU(p, b, area), 0.7, 1e-12);
  EXPECT_NEAR(FaceSetIoU(b, b, area), 1.0, 1e-12);
  EXPECT_NEAR(FaceSetIoU({}, b, area), 0.0, 1e-12);
}

// Through the real binary on a synthetic scan: truth against itself scores 1 in both
// modalities; a prediction with no instances scores 0; another scan is refused.
// Structure classes by area, worked by hand: faces of area 1..5, truth wall wall floor – ceiling,
// prediction wall floor floor wall –. Right: faces 0 and 2, 4 of the truth's 11 m². Wall: 1 m²
// shared of 1 + 2 + 4; floor: 3 of 2 + 3; ceiling: 0 of 5.
TEST(StructureEval, HandComputedAreasAndIoU) {
  using S = StructureClass;
  const StructureEval e =
      EvaluateStructureLabels({S::kWall, S::kWall, S::kFloor, S::kNone, S::kCeiling},
                              {S::kWall, S::kFloor, S::kFloor, S::kWall, S::kNone}, {1, 2, 3, 4, 5});
  EXPECT_DOUBLE_EQ(e.truth_area, 11);
  EXPECT_DOUBLE_EQ(e.right_area, 4);
  ASSERT_EQ(e.iou.size(), 3u);
  EXPECT_EQ(e.iou[0].first, "wall");
  EXPECT_DOUBLE_EQ(e.iou[0].second, 1.0 / 7);
  EXPECT_EQ(e.iou[1].first, "floor");
  EXPECT_DOUBLE_EQ(e.iou[1].second, 0.6);
  EXPECT_EQ(e.iou[2].first, "ceiling");
  EXPECT_DOUBLE_EQ(e.iou[2].second, 0.0);
}

TEST(EvalCli, TruthScoresOneEmptyScoresZeroOtherScanRefused) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunSg3d("synth --out " + dir / "a" + " --seed 7 --rooms 2 --pano-width 256")
                .exit_code,
            0);
  ASSERT_EQ(testing::RunSg3d("synth --out " + dir / "b" + " --seed 8 --rooms 2 --pano-width 256")
                .exit_code,
            0);
  auto self = testing::RunSg3d("eval --gt " + dir / "a/gt.db" + " --pred " + dir / "a/gt.db" +
                               " --stage ground_truth --json");
  ASSERT_EQ(self.exit_code, 0) << self.err;
  const auto j = nlohmann::json::parse(self.out);
  EXPECT_DOUBLE_EQ(j["panorama"]["AP"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["mesh"]["AP"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["mesh"]["AR"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["counts"]["F1"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["counts"]["exact_cell_share"].get<double>(), 1.0);
  EXPECT_EQ(j["counts"]["matched"], j["counts"]["ground_truth"]);
  EXPECT_TRUE(j["poses"].is_null());  // nothing refined in a ground truth
  EXPECT_DOUBLE_EQ(j["structure"]["right_share"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["structure"]["iou"]["wall"].get<double>(), 1.0);
  for (const char* k : {"AP", "AP50", "AP75", "AR", "per_class"}) {
    EXPECT_TRUE(j["panorama"].contains(k)) << k;
  }
  ASSERT_EQ(testing::RunSg3d("ingest " + dir / "a" + " --db " + dir / "x.db").exit_code, 0);
  auto empty =
      testing::RunSg3d("eval --gt " + dir / "a/gt.db" + " --pred " + dir / "x.db" + " --json");
  ASSERT_EQ(empty.exit_code, 0) << empty.err;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(empty.out)["panorama"]["AP"].get<double>(), 0.0);
  // A build that found no object (a detector that found nothing): every true object missed,
  // mesh AP 0, not "not applicable".
  testing::WriteFile(dir / "none.json", "[]");
  ASSERT_EQ(testing::RunSg3d("build " + dir / "a" + " --db " + dir / "z.db --detector import:" +
                             dir / "none.json")
                .exit_code,
            0);
  const auto nothing = nlohmann::json::parse(
      testing::RunSg3d("eval --gt " + dir / "a/gt.db" + " --pred " + dir / "z.db" + " --json")
          .out);
  EXPECT_DOUBLE_EQ(nothing["mesh"]["AP"].get<double>(), 0.0);
  EXPECT_EQ(nothing["mesh"]["predictions"], 0);
  // Its walls, floors and ceilings need no detection: classed from the mesh, nearly all right.
  EXPECT_GT(nothing["structure"]["right_share"].get<double>(), 0.9) << nothing["structure"];
  for (const char* c : {"wall", "floor", "ceiling"}) {
    EXPECT_GT(nothing["structure"]["iou"][c].get<double>(), 0.8) << c;
  }
  EXPECT_TRUE(nlohmann::json::parse(empty.out)["structure"].is_null());  // ingest alone: none
  EXPECT_GT(nothing["mesh"]["ground_truth"].get<int>(), 0);
  // The same mesh under another scan.json (here renamed): a ground truth for it all the same.
  std::filesystem::copy(dir / "a", dir / "c", std::filesystem::copy_options::recursive);
  {
    std::ifstream in(dir / "c/scan.json");
    nlohmann::json scan = nlohmann::json::parse(in);
    scan["name"] = "the same building, renamed";
    std::ofstream(dir / "c/scan.json") << scan.dump(2);
  }
  ASSERT_EQ(testing::RunSg3d("ingest " + dir / "c" + " --db " + dir / "y.db").exit_code, 0);
  const auto renamed = testing::RunSg3d("eval --gt " + dir / "a/gt.db" + " --pred " + dir / "y.db");
  EXPECT_EQ(renamed.exit_code, 0) << renamed.err;
  auto other = testing::RunSg3d("eval --gt " + dir / "b/gt.db" + " --pred " + dir / "x.db");
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.err.find("hold different meshes"), std::string::npos) << other.err;
}

// --seen-by: two captures of one building (panoramas, a walk of posed images) each see faces the
// other does not; scored on the union of what both see, the mesh modality is the same whichever
// capture's gt.db is --gt, and a capture's own cameras added again change nothing.
TEST(EvalCli, SeenByScoresTwoCapturesOnTheSameFaces) {
  testing::TempDir dir;
  const std::string synth = "synth --seed 7 --rooms 2 --pano-width 256 --out ";
  ASSERT_EQ(testing::RunSg3d(synth + dir / "pano").exit_code, 0);
  ASSERT_EQ(testing::RunSg3d(synth + dir / "walk" +
                             " --walk 24 --walk-width 160 --walk-height 120 --no-panoramas")
                .exit_code,
            0);
  ASSERT_EQ(testing::RunSg3d("build " + dir / "pano" + " --db " + dir / "p.db").exit_code, 0);
  auto mesh = [&](const std::string& gt, const std::string& pred, const std::string& more) {
    auto r = testing::RunSg3d("eval --gt " + gt + " --pred " + pred + more + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  };
  const std::string pano_gt = dir / "pano/gt.db", walk_gt = dir / "walk/gt.db";
  const auto own = mesh(pano_gt, dir / "p.db", "");
  const auto again = mesh(pano_gt, dir / "p.db", " --seen-by " + pano_gt);
  EXPECT_EQ(again["mesh"], own["mesh"]);
  EXPECT_EQ(again["counts"], own["counts"]);
  const auto both = mesh(pano_gt, dir / "p.db", " --seen-by " + walk_gt);
  EXPECT_EQ(both["seen_by"], nlohmann::json::array({walk_gt}));
  EXPECT_FALSE(own.contains("seen_by"));
  // The walk's close views see faces no panorama does (under tables, sides of chairs): the
  // panoramas' objects miss them, so the score changes.
  EXPECT_NE(both["mesh"]["AP"], own["mesh"]["AP"]);
  // The union is the union: the same faces from either side.
  const auto swapped = mesh(walk_gt, dir / "p.db", " --seen-by " + pano_gt);
  EXPECT_EQ(swapped["mesh"], both["mesh"]);
  EXPECT_EQ(swapped["counts"], both["counts"]);
  // The truth scores itself perfectly on any faces.
  const auto truth = mesh(pano_gt, pano_gt, " --stage ground_truth --seen-by " + walk_gt);
  EXPECT_DOUBLE_EQ(truth["mesh"]["AP"].get<double>(), 1.0);
  // Another building's cameras see another mesh: refused, naming the option and the file.
  ASSERT_EQ(testing::RunSg3d("synth --out " + dir / "b" + " --seed 8 --rooms 2 --pano-width 256")
                .exit_code,
            0);
  const auto other = testing::RunSg3d("eval --gt " + pano_gt + " --pred " + dir / "p.db" +
                                      " --seen-by " + dir / "b/gt.db");
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.err.find("--seen-by " + dir / "b/gt.db"), std::string::npos) << other.err;
  const auto missing = testing::RunSg3d("eval --gt " + pano_gt + " --pred " + dir / "p.db" +
                                        " --seen-by " + dir / "nowhere.db");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("nowhere.db"), std::string::npos) << missing.err;
}

// --accepted-only: the prediction side is the objects people accepted and their panorama
// instances; the truth stays whole, so recall falls with what is left out.
TEST(EvalCli, AcceptedOnlyScoresTheAcceptedObjects) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunSg3d("synth --out " + dir / "a" + " --seed 7 --rooms 2 --pano-width 256")
                .exit_code,
            0);
  const std::string db = dir / "x.db";
  ASSERT_EQ(testing::RunSg3d("build " + dir / "a" + " --db " + db).exit_code, 0);
  const std::string eval = "eval --gt " + dir / "a/gt.db" + " --pred " + db + " --json";
  auto none = testing::RunSg3d(eval + " --accepted-only");
  ASSERT_EQ(none.exit_code, 0) << none.err;
  auto j = nlohmann::json::parse(none.out);
  EXPECT_TRUE(j["accepted_only"].get<bool>());
  EXPECT_EQ(j["panorama"]["predictions"], 0);
  EXPECT_DOUBLE_EQ(j["mesh"]["AP"].get<double>(), 0.0);  // nobody accepted anything yet
  EXPECT_EQ(j["mesh"]["predictions"], 0);
  ASSERT_EQ(testing::RunSg3d("set " + db + " object 1 review accepted").exit_code, 0);
  auto one = testing::RunSg3d(eval + " --accepted-only");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  j = nlohmann::json::parse(one.out);
  EXPECT_EQ(j["mesh"]["predictions"], 1);
  EXPECT_EQ(j["counts"]["predictions"], 1);
  const auto instances =
      testing::RunSg3d("sql " + db +
                       " \"SELECT count(*) AS n FROM pano_instance WHERE stage = 'project' AND "
                       "object_id = 1\" --json");
  ASSERT_EQ(instances.exit_code, 0) << instances.err;
  EXPECT_EQ(j["panorama"]["predictions"], nlohmann::json::parse(instances.out)[0]["n"]);
  auto all = nlohmann::json::parse(testing::RunSg3d(eval).out);
  EXPECT_GT(all["mesh"]["predictions"].get<int>(), 1);
  EXPECT_FALSE(all.contains("accepted_only"));
  auto aggregate = testing::RunSg3d(eval + " --accepted-only --stage aggregate");
  EXPECT_NE(aggregate.exit_code, 0);
  EXPECT_NE(aggregate.err.find("project stage"), std::string::npos) << aggregate.err;
}

// Counts, hand-computed: faces weigh 1. Truth: chairs A {0..9} and B {10..19} in room r0, a bed
// {20..29} in r1. Predicted: chair {0..7} (IoU 0.8 with A: a match), chair {8, 9} (0.2: none),
// couch {10..19} (B's faces, wrong class), bed {20..24} (IoU exactly 0.5: a match).
TEST(CountEval, HandComputedMatchesAndCells) {
  auto range = [](uint32_t a, uint32_t b) {
    std::vector<uint32_t> v;
    for (uint32_t f = a; f < b; ++f) v.push_back(f);
    return v;
  };
  const std::vector<CountObject> gt = {{"chair", 0, range(0, 10), 11},
                                       {"chair", 0, range(10, 20), 12},
                                       {"bed", 1, range(20, 30), 13}};
  const std::vector<CountObject> pred = {{"chair", 0, range(0, 8), 1},
                                         {"chair", 0, range(8, 10), 2},
                                         {"couch", 0, range(10, 20), 3},
                                         {"bed", 1, range(20, 25), 4}};
  const CountEval e = EvaluateCounts(gt, pred, {"r0", "r1"}, std::vector<double>(30, 1.0));
  EXPECT_EQ(e.matched, 2u);
  ASSERT_EQ(e.objects.size(), 4u);
  EXPECT_EQ(e.objects[0].truth, std::optional<int64_t>(11));
  EXPECT_EQ(e.objects[1].truth, std::nullopt);
  EXPECT_EQ(e.objects[2].truth, std::nullopt);
  EXPECT_EQ(e.objects[3].truth, std::optional<int64_t>(13));
  EXPECT_DOUBLE_EQ(*e.precision, 0.5);
  EXPECT_DOUBLE_EQ(*e.recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(*e.f1, 4.0 / 7.0);
  EXPECT_DOUBLE_EQ(*e.pred_per_true, 4.0 / 3.0);
  ASSERT_EQ(e.cells.size(), 3u);  // (r0, chair) 2 vs 2, (r0, couch) 1 vs 0, (r1, bed) 1 vs 1
  EXPECT_EQ(e.exact_cells, 2u);
  EXPECT_DOUBLE_EQ(*e.exact_share, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(*e.mean_abs_error, 1.0 / 3.0);
  for (const CountCell& c : e.cells) {
    if (c.cls == "couch") {
      EXPECT_EQ(c.room, "r0");
      EXPECT_EQ(c.predicted, 1u);
      EXPECT_EQ(c.truth, 0u);
    }
  }
  // Nothing predicted: recall 0, precision undefined; nothing at all: every share undefined.
  const CountEval none = EvaluateCounts(gt, {}, {"r0", "r1"}, std::vector<double>(30, 1.0));
  EXPECT_FALSE(none.precision);
  EXPECT_DOUBLE_EQ(*none.recall, 0.0);
  EXPECT_DOUBLE_EQ(*none.f1, 0.0);
  const CountEval empty = EvaluateCounts({}, {}, {}, {});
  EXPECT_FALSE(empty.f1 || empty.recall || empty.exact_share);
}

// sg3d truth: a ground truth built from a scan and per-face labels (objects with classes, rooms
// with categories) scores a build exactly as the synthetic ground truth does on the mesh
// (same faces; the scan's poses are exact here), and bad labels leave no file behind.
TEST(TruthCli, LabelsMakeAGroundTruthThatScoresLikeTheSyntheticOne) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunSg3d("synth --out " + dir / "s" +
                             " --seed 9 --rooms 3 --pano-width 256 --pose-noise 0 "
                             "--pose-noise-deg 0")
                .exit_code,
            0);
  std::string objects, rooms;
  {
    auto gt = db::Database::Open(dir / "s/gt.db", db::Database::Mode::kReadOnly);
    db::Statement n = gt->Prepare("SELECT face_count FROM mesh");
    ASSERT_TRUE(n.Step());
    std::vector<std::string> o(n.Int(0), "-"), r(n.Int(0), "-");
    db::Statement s = gt->Prepare(
        "SELECT f.face_id, o.id, o.class, r.name, r.scene_category FROM face_segment f "
        "LEFT JOIN object o ON o.id = f.object_id LEFT JOIN room r ON r.id = f.room_id");
    while (s.Step()) {
      if (!s.IsNull(1)) o[s.Int(0)] = "thing " + s.Text(1) + "\t" + s.Text(2);
      if (!s.IsNull(3)) r[s.Int(0)] = s.Text(3) + "\t" + s.Text(4);
    }
    for (size_t f = 0; f < o.size(); ++f) {
      objects += o[f] + "\n";
      rooms += r[f] + "\n";
    }
  }
  testing::WriteFile(dir / "objects.txt", objects);
  testing::WriteFile(dir / "s/rooms.txt", rooms);
  nlohmann::json scan = nlohmann::json::parse(testing::ReadFile(dir / "s/scan.json"));
  scan["rooms"] = "rooms.txt";
  testing::WriteFile(dir / "s/scan.json", scan.dump(2));
  auto t = testing::RunSg3d("truth " + dir / "s" + " --db " + dir / "t.db --objects " +
                            dir / "objects.txt");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("truth: 14 objects, 3 rooms"), std::string::npos) << t.out;
  {  // The label file's object names are kept, one per true object.
    auto truth = db::Database::Open(dir / "t.db", db::Database::Mode::kReadOnly);
    db::Statement names = truth->Prepare(
        "SELECT count(*), count(DISTINCT a.value), min(a.value) FROM object o JOIN attribute a "
        "ON a.node_type = 'object' AND a.node_id = o.id AND a.key = 'name'");
    ASSERT_TRUE(names.Step());
    EXPECT_EQ(names.Int(0), 14);
    EXPECT_EQ(names.Int(1), 14);
    EXPECT_EQ(names.Text(2).rfind("thing ", 0), 0u) << names.Text(2);
    // Completed as a build is: measures, every pair of the 14 objects, their boxes.
    EXPECT_EQ(testing::Int(*truth, "SELECT count(*) FROM object WHERE volume > 0"), 14);
    EXPECT_EQ(testing::Int(*truth, "SELECT count(*) FROM object_pair"), 14 * 13 / 2);
    EXPECT_EQ(testing::Int(*truth, "SELECT count(*) FROM object_box"), 14);
  }
  ASSERT_EQ(testing::RunSg3d("build " + dir / "s" + " --db " + dir / "b.db").exit_code, 0);
  auto eval = [&](const std::string& gt) {
    const auto r = testing::RunSg3d("eval --gt " + gt + " --pred " + dir / "b.db" + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  };
  const auto synthetic = eval(dir / "s/gt.db"), built = eval(dir / "t.db");
  EXPECT_DOUBLE_EQ(built["mesh"]["AP"].get<double>(), synthetic["mesh"]["AP"].get<double>());
  EXPECT_EQ(built["counts"]["matched"], synthetic["counts"]["matched"]);
  EXPECT_DOUBLE_EQ(built["rooms"]["mIoU"].get<double>(), synthetic["rooms"]["mIoU"].get<double>());
  EXPECT_EQ(built["rooms"]["category_accuracy"], synthetic["rooms"]["category_accuracy"]);
  EXPECT_GT(built["panorama"]["ground_truth"].get<int>(), 20);

  // An unknown class: one line naming the file and the line; no database left behind.
  testing::WriteFile(dir / "bad.txt", "a\tunicorn\n" + objects.substr(objects.find('\n') + 1));
  t = testing::RunSg3d("truth " + dir / "s" + " --db " + dir / "u.db --objects " + dir / "bad.txt");
  EXPECT_NE(t.exit_code, 0);
  EXPECT_EQ(testing::Lines(t.err), 1u) << t.err;
  EXPECT_NE(t.err.find("bad.txt: line 1: 'unicorn' is not a COCO class"), std::string::npos)
      << t.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "u.db"));
  // An existing file is not overwritten.
  t = testing::RunSg3d("truth " + dir / "s" + " --db " + dir / "t.db --objects " +
                       dir / "objects.txt");
  EXPECT_NE(t.exit_code, 0);
  EXPECT_NE(t.err.find("exists"), std::string::npos) << t.err;
}

TEST(RoomEval, HandComputedOverlapsAndSegmentationErrors) {
  // Six faces; areas 1 1 1 1 2 2. True rooms: {0,1,2} and {3,4,5}; predicted: {0,1}, {2,3},
  // {4,5}. IoU(g0,p0) = 2/3, IoU(g1,p2) = 4/5; both true rooms are split in two.
  const std::vector<double> area = {1, 1, 1, 1, 2, 2};
  const std::vector<int32_t> gt = {0, 0, 0, 1, 1, 1}, pred = {0, 0, 1, 1, 2, 2};
  RoomEval e =
      EvaluateRoomLabels(gt, {"kitchen", "bedroom"}, pred, {"kitchen", "", "bedroom"}, area);
  EXPECT_EQ(e.gt_rooms, 2u);
  EXPECT_EQ(e.pred_rooms, 3u);
  EXPECT_EQ(e.matched, 2u);
  EXPECT_NEAR(e.mean_iou, (2.0 / 3 + 0.8) / 2, 1e-12);
  EXPECT_EQ(e.over_segmented, 2u);
  EXPECT_EQ(e.under_segmented, 0u);
  ASSERT_TRUE(e.category_accuracy);
  EXPECT_DOUBLE_EQ(*e.category_accuracy, 1.0);
  e = EvaluateRoomLabels(gt, {"kitchen", "bedroom"}, pred, {"bathroom", "", "bedroom"}, area);
  EXPECT_DOUBLE_EQ(*e.category_accuracy, 0.5);
  // One predicted room over two true ones: under-segmented; it matches the larger one (IoU
  // 1.5 / 2.5), the other true room scores 0, and the categories differ.
  e = EvaluateRoomLabels({0, 1}, {"a", "b"}, {0, 0}, {"a"}, {1, 1.5});
  EXPECT_EQ(e.under_segmented, 1u);
  EXPECT_EQ(e.over_segmented, 0u);
  EXPECT_NEAR(e.mean_iou, 0.6 / 2, 1e-12);
  ASSERT_TRUE(e.category_accuracy);
  EXPECT_DOUBLE_EQ(*e.category_accuracy, 0.0);
  // No match at IoU ≥ 0.5: no category accuracy.
  e = EvaluateRoomLabels({0, 0, 0}, {"a"}, {0, 1, 2}, {"a", "a", "a"}, {1, 1, 1});
  EXPECT_FALSE(e.category_accuracy);
  // A 0.5 m² closet beside a 10 m² bedroom, both in one predicted room: under a tenth of it, so
  // not "under-segmented", but swallowed whole. (The merged room above swallowed room a.)
  e = EvaluateRoomLabels({0, 0, 1}, {"bedroom", "closet"}, {0, 0, 0}, {"bedroom"}, {5, 5, 0.5});
  EXPECT_EQ(e.under_segmented, 0u);
  EXPECT_EQ(e.swallowed, 1u);
  EXPECT_EQ(EvaluateRoomLabels({0, 1}, {"a", "b"}, {0, 0}, {"a"}, {1, 1.5}).swallowed, 1u);
  EXPECT_EQ(EvaluateRoomLabels(gt, {"kitchen", "bedroom"}, pred, {"", "", ""}, area).swallowed,
            0u);  // split rooms are not swallowed
}

}  // namespace
}  // namespace sg3d
