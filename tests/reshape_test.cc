// Drawn masks and added objects (edits/reshape.h, docs/SERVE.md "Drawing masks and adding
// objects") on a synthetic building whose truth (gt.db) says what each object covers: a person
// who draws an object's true outline on its verification view gets that outline back from the
// mesh; an added object is in every table the pipeline writes and an undo puts every row back;
// a rerun of the project stage keeps both.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "framing/frame_set.h"
#include "framing/image_io.h"
#include "pipeline/review.h"
#include "query/scene_query.h"
#include "raycast/raycast_scene.h"
#include "tests/test_support.h"
#include "util/rle.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;
using testing::ErrorOf;
using testing::ExpectSameTables;
using testing::Int;
using testing::RunSg3d;
using testing::TempDir;

std::string S(int64_t v) { return std::to_string(v); }
void Quiet(const std::string&) {}

// Every table a reshape or its reruns touch, whole.
std::map<std::string, std::string> Tables(db::Database& db) {
  return testing::DumpTables(
      db, {"SELECT * FROM object ORDER BY id", "SELECT * FROM face_segment ORDER BY face_id",
        "SELECT * FROM pano_instance ORDER BY id", "SELECT * FROM attribute ORDER BY id",
        "SELECT * FROM object_pair ORDER BY 1, 2", "SELECT * FROM object_relation ORDER BY 1, 2, 3",
        "SELECT * FROM voxel ORDER BY 1, 2, 3, 4, 5", "SELECT * FROM room ORDER BY id"});
}

std::vector<uint32_t> FacesOf(db::Database& db, int64_t object) {
  std::vector<uint32_t> out;
  db::Statement s = db.Prepare("SELECT face_id FROM face_segment WHERE object_id = ?1 ORDER BY 1");
  s.BindAll(object);
  while (s.Step()) out.push_back(static_cast<uint32_t>(s.Int(0)));
  return out;
}

double IoU(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  size_t both = 0, either = 0;
  for (size_t p = 0; p < a.size(); ++p) both += a[p] && b[p], either += a[p] || b[p];
  return either ? static_cast<double>(both) / either : 1.0;
}

// What a person who knows the truth draws: a true object's pixels in a view, and the view.
struct Drawing {
  int64_t camera = 0;
  FrameSpec frame;
  query::CameraSpec spec;
  std::vector<uint8_t> mask;
};

class Reshape : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    scan_ = *dir_ / "scan";
    ASSERT_EQ(RunSg3d("synth --out " + scan_ + " --seed 4 --rooms 3 --pano-width 512").exit_code,
              0);
    const auto b = RunSg3d("build " + scan_ + " --db " + (*dir_ / "b.db"));
    ASSERT_EQ(b.exit_code, 0) << b.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Copy(const std::string& name) {
    const std::string path = *dir_ / name;
    fs::copy_file(*dir_ / "b.db", path, fs::copy_options::overwrite_existing);
    return path;
  }
  // True object `gt_object`'s faces (gt.db, the same mesh).
  static std::vector<uint32_t> TrueFaces(int64_t gt_object) {
    auto gt = db::Database::Open(scan_ + "/gt.db", db::Database::Mode::kReadOnly);
    return FacesOf(*gt, gt_object);
  }
  // The verification view of a true object (centred on its box, 20 % context) from the
  // panorama that sees most of it, and its true visible pixels there.
  static Drawing Draw(db::Database& db, const Mesh& mesh, const RaycastScene& scene,
                      const std::vector<uint32_t>& truth) {
    std::vector<int> label(mesh.NumFaces(), -1);
    for (uint32_t f : truth) label[f] = 0;
    Drawing best;
    size_t most = 0;
    for (const db::PanoramaRow& cam : db::ReadCameraImages(db)) {
      const std::vector<uint32_t> l = scene.LabelImage(cam.world_from_camera, cam.Model(), label);
      const size_t n = static_cast<size_t>(std::count(l.begin(), l.end(), 1u));
      if (n > most) most = n, best.camera = cam.id;
    }
    EXPECT_GT(most, 0u);
    const query::CameraSpec pano = query::StoredCamera(db, best.camera);
    best.frame = CropFrame(pano.world_from_camera, mesh.FaceSetExtent(truth).box, 480);
    best.spec =
        query::FrameCamera(pano.world_from_camera, best.frame.PanoFromFrame(), best.frame.Model());
    const std::vector<uint32_t> l =
        scene.LabelImage(best.spec.world_from_camera, best.spec.Pinhole(), label);
    best.mask.resize(l.size());
    for (size_t p = 0; p < l.size(); ++p) best.mask[p] = l[p] == 1;
    return best;
  }
  // The first true object that no built object holds a fifth of, and its class (a built
  // object holds the faces panoramas see, often under half of the true object's).
  static std::pair<int64_t, std::string> Missing(db::Database& db) {
    auto gt = db::Database::Open(scan_ + "/gt.db", db::Database::Mode::kReadOnly);
    db::Statement s = gt->Prepare("SELECT id, class FROM object ORDER BY id");
    db::Statement o = db.Prepare("SELECT object_id FROM face_segment WHERE face_id = ?1");
    while (s.Step()) {
      const std::vector<uint32_t> faces = FacesOf(*gt, s.Int(0));
      std::map<int64_t, size_t> in;
      for (uint32_t f : faces) {
        o.BindAll(static_cast<int64_t>(f));
        if (o.Step() && !o.IsNull(0)) ++in[o.Int(0)];
        o.Reset();
      }
      if (std::none_of(in.begin(), in.end(),
                       [&](const auto& kv) { return 5 * kv.second > faces.size(); })) {
        return {s.Int(0), s.Text(1)};
      }
    }
    return {0, ""};
  }
  // The object's visible pixels in the drawing's view, as the query layer computes them.
  static std::vector<uint8_t> Seen(db::Database& db, const Drawing& d, int64_t object) {
    query::SceneQuery q(db);
    return DecodeMask(q.Mask(d.spec, object, query::MaskKind::kVisible));
  }
  static TempDir* dir_;
  static std::string scan_;
};
TempDir* Reshape::dir_ = nullptr;
std::string Reshape::scan_;

// An object that lost half its faces gets them back from its true outline drawn on its
// verification view: cast to the mesh and projected into the same view, the object's mask is
// what was drawn (IoU ≥ 0.95); its faces, box and instances follow, and an undo restores
// every row.
TEST_F(Reshape, ADrawnMaskCastToTheMeshIsWhatWasDrawn) {
  auto db = db::Database::Open(Copy("mask.db"), db::Database::Mode::kExisting);
  const Mesh mesh = db::ReadMesh(*db);
  const RaycastScene scene(mesh);
  // The largest couch and the true object it is.
  const int64_t object = Int(*db,
                             "SELECT object_id FROM face_segment f JOIN object o ON o.id = "
                             "f.object_id WHERE o.class = 'couch' GROUP BY object_id "
                             "ORDER BY count(*) DESC LIMIT 1");
  const std::vector<uint32_t> held = FacesOf(*db, object);
  int64_t gt_object = 0;
  {
    auto gt = db::Database::Open(scan_ + "/gt.db", db::Database::Mode::kReadOnly);
    std::map<int64_t, int> shared;
    db::Statement s = gt->Prepare("SELECT object_id FROM face_segment WHERE face_id = ?1");
    for (uint32_t f : held) {
      s.BindAll(static_cast<int64_t>(f));
      if (s.Step() && !s.IsNull(0)) ++shared[s.Int(0)];
      s.Reset();
    }
    for (const auto& [o, n] : shared) {
      if (!gt_object || n > shared[gt_object]) gt_object = o;
    }
  }
  ASSERT_GT(gt_object, 0);
  const Drawing d = Draw(*db, mesh, scene, TrueFaces(gt_object));
  const double area = testing::Real(*db, "SELECT surface_area FROM object WHERE id = " + S(object));
  // A mask that lost half the object: its first half of faces, by id, no longer its own.
  const std::vector<int64_t> half(held.begin(), held.begin() + held.size() / 2);
  ReshapeObject(*db, {object, "", {}, half, "ann"}, Quiet);
  const double broken = IoU(Seen(*db, d, object), d.mask);
  EXPECT_LT(broken, 0.8);
  const auto before = Tables(*db);
  const auto [change, id] = DrawMask(*db, {object, "", {}, {}, "ann"}, d.spec.world_from_camera,
                                     d.spec.Pinhole(), d.mask, Quiet);
  EXPECT_EQ(id, object);
  const double fixed = IoU(Seen(*db, d, object), d.mask);
  RecordProperty("iou_before", std::to_string(broken));
  RecordProperty("iou_after", std::to_string(fixed));
  EXPECT_GE(fixed, 0.95) << "before the drawing " << broken;
  // The faces it regained: the box and area grew back towards the whole couch's.
  EXPECT_GT(testing::Real(*db, "SELECT surface_area FROM object WHERE id = " + S(object)),
            0.6 * area);
  // Its final instance in the drawing's panorama is its faces' back-projection: every pixel
  // of it sees one of its faces.
  {
    db::Statement s = db->Prepare(
        "SELECT mask_rle, c.height, c.width FROM pano_instance i JOIN camera c ON c.id = "
        "i.camera_id WHERE object_id = ?1 AND stage = 'project' AND camera_id = ?2");
    s.BindAll(object, d.camera);
    ASSERT_TRUE(s.Step());
    const std::vector<uint8_t> m = DecodeMask(
        RleFromString(s.Text(0), static_cast<int>(s.Int(1)), static_cast<int>(s.Int(2))));
    std::vector<int> label(mesh.NumFaces(), -1);
    for (uint32_t f : FacesOf(*db, object)) label[f] = 0;
    const query::CameraSpec pano = query::StoredCamera(*db, d.camera);
    const std::vector<uint32_t> l = scene.LabelImage(
        pano.world_from_camera,
        EquirectangularModel(static_cast<int>(s.Int(2)), static_cast<int>(s.Int(1))), label);
    for (size_t p = 0; p < m.size(); ++p) ASSERT_EQ(m[p], l[p] == 1) << "pixel " << p;
  }
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change WHERE id = " + S(change) +
                         " AND column = 'mask' AND changed_by = 'ann' AND new_value = " +
                         S(static_cast<int64_t>(FacesOf(*db, object).size()))),
            1);
  UndoChange(*db, change, "ann", Quiet);
  ExpectSameTables(before, Tables(*db));
  EXPECT_NE(ErrorOf([&] { UndoChange(*db, change + 1, "ann", Quiet); }).find("draw it again"),
            std::string::npos);
}

// The object the pipeline missed (the truth has 22, the build 21), drawn with its class on the
// panorama that sees most of it: a new object, source 'manual', in object, face_segment,
// pano_instance, the pairs and relations, sg3d eval and the export; the undo restores every row.
TEST_F(Reshape, AnAddedObjectIsInEveryTableAndItsUndoRestoresEveryRow) {
  const std::string path = Copy("add.db");
  auto db = db::Database::Open(path, db::Database::Mode::kExisting);
  const Mesh mesh = db::ReadMesh(*db);
  const RaycastScene scene(mesh);
  const auto [missing, cls] = Missing(*db);
  ASSERT_GT(missing, 0) << "the build found every true object";
  const Drawing d = Draw(*db, mesh, scene, TrueFaces(missing));
  const int64_t objects = Int(*db, "SELECT count(*) FROM object");
  const std::string eval_before =
      RunSg3d("eval --pred " + path + " --gt " + scan_ + "/gt.db --json").out;
  const auto before = Tables(*db);
  const auto [change, id] = DrawMask(*db, {0, cls, {}, {}, "ann"}, d.spec.world_from_camera,
                                     d.spec.Pinhole(), d.mask, Quiet);
  const std::string o = S(id);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE id = " + o +
                         " AND source = 'manual' "
                         "AND class = '" +
                         cls + "' AND score = 1 AND review = 'accepted' AND room_id IS NOT NULL"),
            1);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + o), 0);
  EXPECT_GE(IoU(Seen(*db, d, id), d.mask), 0.95);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM pano_instance WHERE object_id = " + o +
                         " AND stage = 'project' AND camera_id = " + S(d.camera)),
            0);
  EXPECT_EQ(Int(*db, "SELECT views FROM object WHERE id = " + o),
            Int(*db, "SELECT count(DISTINCT camera_id) FROM pano_instance WHERE object_id = " + o));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object_pair WHERE " + o + " IN (object_a, object_b)"),
            objects);
  EXPECT_GT(Int(*db, "SELECT count(*) FROM object_relation WHERE " + o + " IN (subject, object)"),
            0);
  EXPECT_GT(Int(*db, "SELECT voxel_count FROM object WHERE id = " + o), 0);
  // sg3d eval counts it, and the export writes it.
  db.reset();
  const std::string eval_after =
      RunSg3d("eval --pred " + path + " --gt " + scan_ + "/gt.db --json").out;
  const auto counts = [](const std::string& text) {
    return nlohmann::json::parse(text).at("counts");
  };
  EXPECT_EQ(counts(eval_after)["predictions"], counts(eval_before)["predictions"].get<int>() + 1);
  bool listed = false;
  const nlohmann::json scored = counts(eval_after)["objects"];
  for (const auto& e : scored) listed = listed || e["id"] == id;
  EXPECT_TRUE(listed) << "sg3d eval does not list the added object ";
  const std::string out = *dir_ / "add_export";
  ASSERT_EQ(RunSg3d("export " + path + " --out " + out + " --format json").exit_code, 0);
  EXPECT_NE(testing::RunCommand("grep -rlE '\"object_id\": *" + o + "([^0-9]|$)' " + out).out, "");
  db = db::Database::Open(path, db::Database::Mode::kExisting);
  UndoChange(*db, change, "ann", Quiet);
  ExpectSameTables(before, Tables(*db));
}

// Through the CLI, then a rerun of the project stage: the added object keeps its faces and gets
// its instances back; a mask drawn on an automatic object is made again on the new object that
// is the same thing, signed "(carried over)"; verified, both are in --accepted-only.
TEST_F(Reshape, ARerunKeepsAddedObjectsAndMakesDrawnMasksAgain) {
  const std::string path = Copy("rerun.db");
  int64_t object = 0;
  std::vector<uint32_t> removed;
  {
    auto db = db::Database::Open(path, db::Database::Mode::kExisting);
    const Mesh mesh = db::ReadMesh(*db);
    const RaycastScene scene(mesh);
    const auto [missing, cls] = Missing(*db);
    ASSERT_GT(missing, 0);
    const Drawing d = Draw(*db, mesh, scene, TrueFaces(missing));
    Image8 png;
    png.Resize(d.frame.size, d.frame.size, 3);
    for (size_t p = 0; p < d.mask.size(); ++p) png.data[3 * p] = d.mask[p] ? 255 : 0;
    WriteColorImage(png, *dir_ / "cup.png");
    const std::string cam = db::ReadCameraImages(*db)[d.camera - 1].name;
    auto r =
        RunSg3d("reshape " + path + " 0 --class " + testing::ShellQuote(cls) + " --mask " +
                (*dir_ / "cup.png") + " --camera " + cam + " --yaw " +
                std::to_string(d.frame.yaw_deg) + " --pitch " + std::to_string(d.frame.pitch_deg) +
                " --fov " + std::to_string(d.frame.fov_deg));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("added object"), std::string::npos) << r.out;
    object = Int(*db, "SELECT min(id) FROM object WHERE class = 'couch'");
    const std::vector<uint32_t> held = FacesOf(*db, object);
    removed.assign(held.begin(), held.begin() + 20);
    std::string list;
    for (uint32_t f : removed) list += (list.empty() ? "" : ",") + S(f);
    r = RunSg3d("reshape " + path + " " + S(object) + " --remove " + list + " --by bea");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  auto faces_of_added = [&] {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    return FacesOf(*db, Int(*db, "SELECT id FROM object WHERE source = 'manual'"));
  };
  const std::vector<uint32_t> added = faces_of_added();
  ASSERT_FALSE(added.empty());
  const auto b = RunSg3d("build " + scan_ + " --db " + path + " --from project");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE((b.out + b.err).find("1 people's drawn masks made again"), std::string::npos)
      << b.out << b.err;
  EXPECT_EQ(faces_of_added(), added);
  auto db = db::Database::Open(path, db::Database::Mode::kExisting);
  const int64_t manual = Int(*db, "SELECT id FROM object WHERE source = 'manual'");
  EXPECT_GT(Int(*db, "SELECT count(*) FROM pano_instance WHERE stage = 'project' AND object_id = " +
                         S(manual)),
            0);
  const int64_t carried = Int(*db,
                              "SELECT row_id FROM manual_change WHERE column = 'mask' AND "
                              "changed_by = 'bea (carried over)'");
  EXPECT_GT(carried, object);  // a new object: the rerun numbers above every old id
  for (uint32_t f : removed) {
    EXPECT_NE(Int(*db, "SELECT coalesce(object_id, -1) FROM face_segment WHERE face_id = " + S(f)),
              carried);
  }
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object_reshape"), 2);
  // Verified, both are among the accepted objects an export writes.
  db->Exec("UPDATE object SET review = 'accepted' WHERE id IN (" + S(manual) + ", " + S(carried) +
           ")");
  db.reset();
  const std::string out = *dir_ / "accepted";
  ASSERT_EQ(
      RunSg3d("export " + path + " --out " + out + " --format json --accepted-only").exit_code, 0);
  for (int64_t o : {manual, carried}) {
    EXPECT_NE(testing::RunCommand("grep -rlE '\"object_id\": *" + S(o) + "([^0-9]|$)' " + out).out,
              "")
        << "object " << o;
  }
  // A re-ingest of the same scan deletes every object, the added one too: the project stage
  // adds it again from its faces.
  const auto again = RunSg3d("build " + scan_ + " --db " + path + " --from ingest");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(faces_of_added(), added);
  // The added object's undo after the reruns frees its faces.
  db = db::Database::Open(path, db::Database::Mode::kExisting);
  const int64_t readded = Int(*db, "SELECT id FROM object WHERE source = 'manual'");
  EXPECT_GT(readded, manual);
  const int64_t add_change = Int(*db, "SELECT change_id FROM object_reshape WHERE added = 1");
  UndoChange(*db, add_change, "ann", Quiet);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE source = 'manual'"), 0);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + S(readded)), 0);
}

// Refusals name what was wrong and write nothing.
TEST_F(Reshape, RefusalsNameTheObjectAndWriteNothing) {
  auto db = db::Database::Open(Copy("refuse.db"), db::Database::Mode::kExisting);
  const auto before = Tables(*db);
  const int64_t id = Int(*db, "SELECT min(id) FROM object");
  const std::vector<uint32_t> held = FacesOf(*db, id);
  const int64_t other = Int(*db, "SELECT max(id) FROM object");
  const std::vector<uint32_t> theirs = FacesOf(*db, other);
  const int64_t outside =
      Int(*db, "SELECT face_id FROM face_segment WHERE object_id IS NULL LIMIT 1");
  auto error = [&](const edits::Reshape& r) {
    return ErrorOf([&] { ReshapeObject(*db, r, Quiet); });
  };
  EXPECT_NE(error({0, "", {outside}, {}, "x"}).find("no class given"), std::string::npos);
  EXPECT_NE(error({0, "dragon", {outside}, {}, "x"}).find("'dragon' is not a COCO class"),
            std::string::npos);
  EXPECT_NE(error({99999, "", {outside}, {}, "x"}).find("mask: no object 99999"),
            std::string::npos);
  EXPECT_NE(error({id, "", {-1}, {}, "x"}).find("face -1 is not one of the mesh's"),
            std::string::npos);
  EXPECT_NE(error({id, "", {}, {outside}, "x"}).find("to remove is not the object's"),
            std::string::npos);
  EXPECT_NE(error({id, "", {held[0]}, {}, "x"}).find("changes no face"), std::string::npos);
  EXPECT_NE(error({id, "", {}, {held.begin(), held.end()}, "x"}).find("reject it instead"),
            std::string::npos);
  EXPECT_NE(error({id, "", {theirs.begin(), theirs.end()}, {}, "x"})
                .find("takes every face of object " + S(other)),
            std::string::npos);
  EXPECT_NE(error({0, "cup", {}, {}, "x"}).find("covers no face"), std::string::npos);
  ExpectSameTables(before, Tables(*db));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change"), 0);
  // A mask that changes another object's faces makes a later undo of the first wait.
  const int64_t first = ReshapeObject(*db, {id, "", {theirs[0]}, {}, "x"}, Quiet).first;
  const auto second = ReshapeObject(*db, {other, "", {held[1]}, {}, "x"}, Quiet).first;
  EXPECT_NE(ErrorOf([&] {
              UndoChange(*db, first, "x", Quiet);
            }).find("a later merge, split or drawn mask (change " + S(second) + ")"),
            std::string::npos);
  UndoChange(*db, second, "x", Quiet);
  UndoChange(*db, first, "x", Quiet);
  ExpectSameTables(before, Tables(*db));
}

}  // namespace
}  // namespace sg3d
