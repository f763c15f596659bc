// sg3d export (docs/EXPORT.md): the files' labels are the query layer's for the same camera,
// the COCO files hold together, splits do not leak, bad input is refused.
#include "export/export.h"
#include "export/writer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "db/database.h"
#include "db/readers.h"
#include "edits/edit.h"
#include "geometry/structure.h"
#include "query/scene_query.h"
#include "tests/test_support.h"
#include "util/error.h"
#include "util/rle.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ErrorOf;
using testing::RunSg3d;
using testing::ShellQuote;
using testing::TempDir;

class ExportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const std::string d = dir_->path();
    ASSERT_EQ(
        RunSg3d("synth --out " + ShellQuote(d + "/scan") + " --seed 4 --rooms 3 --pano-width 256")
            .exit_code,
        0);
    const auto b = RunSg3d("build " + ShellQuote(d + "/scan") + " --db " + ShellQuote(d + "/b.db"));
    ASSERT_EQ(b.exit_code, 0) << b.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Db() { return dir_->path() + "/b.db"; }
  static TempDir* dir_;
};
TempDir* ExportTest::dir_ = nullptr;

query::CameraSpec SpecOf(const json& camera) {
  query::CameraSpec s;
  s.panorama = camera["projection"] == "equirectangular";
  s.width = camera["width"];
  s.height = camera["height"];
  const json& p = camera["world_from_camera"];
  const auto pos = p["position"].get<std::vector<double>>();
  const auto rot = p["rotation"].get<std::vector<double>>();
  s.world_from_camera.position = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  s.world_from_camera.rotation = Eigen::Quaterniond(rot[0], rot[1], rot[2], rot[3]);
  if (!s.panorama) {
    s.fx = camera["intrinsics"]["fx"], s.fy = camera["intrinsics"]["fy"];
    s.cx = camera["intrinsics"]["cx"], s.cy = camera["intrinsics"]["cy"];
  }
  return s;
}

TEST_F(ExportTest, LabelsAreTheQueryLayersForThatCamera) {
  TempDir out;
  ExportOptions o;
  o.views = {"panoramas", "sample:2,size=128,fov=70-90", "sample:1,size=160x120"};
  o.split = "train=0.5,val=0.5";
  const ExportResult r = Export({Db()}, out.path(), o);
  EXPECT_GT(r.views, 0u);
  EXPECT_GT(r.objects, 0u);
  auto db = db::Database::Open(Db(), db::Database::Mode::kReadOnly);
  query::SceneQuery q(*db);
  size_t checked = 0, relations = 0;
  for (const auto& e : fs::directory_iterator(out / "json")) {
    const json j = json::parse(testing::ReadFile(e.path().string()));
    ASSERT_TRUE(fs::exists(out / ("images/" + j["image"]["file_name"].get<std::string>())));
    query::CameraSpec spec = SpecOf(j["image"]["camera"]);
    if (spec.panorama) spec = q.NamedCamera(j["image"]["panorama"]);
    std::set<int64_t> kept;
    for (const json& a : j["objects"]) {
      const int64_t id = a["object_id"];
      kept.insert(id);
      // The masks are amodal_mask()'s pixels, as compressed COCO RLE.
      EXPECT_EQ(a["segmentation"]["counts"],
                RleToString(q.Mask(spec, id, query::MaskKind::kVisible)));
      EXPECT_EQ(a["amodal_segmentation"]["counts"],
                RleToString(q.Mask(spec, id, query::MaskKind::kAmodal)));
      const Rle vis = RleFromString(a["segmentation"]["counts"], spec.height, spec.width);
      EXPECT_EQ(static_cast<int64_t>(vis.Area()), a["area"].get<int64_t>());
      const auto& box = a["bbox"];
      EXPECT_GE(box[0].get<int>(), 0);
      EXPECT_LE(box[0].get<int>() + box[2].get<int>(), spec.width);
      EXPECT_LE(box[1].get<int>() + box[3].get<int>(), spec.height);
      ++checked;
    }
    // Spatial order and occlusion among the view's objects are the query layer's.
    std::set<std::tuple<int64_t, std::string, int64_t>> rels;
    for (const json& rel : j["relationships"]) {
      rels.insert({rel["subject"].get<int64_t>(), rel["predicate"].get<std::string>(),
                   rel["object"].get<int64_t>()});
    }
    for (const query::SpatialRow& s : q.SpatialOrder(spec)) {
      if (s.kind != "object" || !kept.count(s.a) || !kept.count(s.b)) continue;
      if (s.horizontal == "left") {
        EXPECT_TRUE(rels.count({s.a, "left of", s.b}));
      }
      if (s.depth == "behind") {
        EXPECT_TRUE(rels.count({s.a, "behind", s.b}));
      }
      if (s.vertical == "above") {
        EXPECT_TRUE(rels.count({s.a, "above", s.b}));
      }
      ++relations;
    }
    for (const query::OcclusionRow& c : q.Occlusion(spec)) {
      if (kept.count(c.occluder) && kept.count(c.occludee)) {
        EXPECT_TRUE(rels.count({c.occluder, "occludes", c.occludee}));
      }
    }
    for (const auto& [s, p, o2] : rels) EXPECT_NE(s, o2) << p;  // no self-relationships
  }
  EXPECT_GT(checked, 10u);
  EXPECT_GT(relations, 0u);
}

TEST_F(ExportTest, CocoFilesHoldTogetherAndSplitsDoNotLeak) {
  TempDir out;
  ExportOptions o;
  o.views = {"panoramas", "sample:1,size=96"};
  o.formats = {"coco"};
  o.split = "train=0.6,val=0.4";
  o.seed = 3;
  // Two databases of one building name make one dataset: unique ids and file names.
  const ExportResult r = Export({Db(), Db()}, out.path(), o);
  EXPECT_EQ(static_cast<size_t>(
                std::distance(fs::directory_iterator(out / "images"), fs::directory_iterator())),
            r.views);
  std::set<int64_t> image_ids, annotation_ids;
  std::map<std::string, std::set<std::string>> splits_of_room;
  for (const char* split : {"train", "val"}) {
    const json c =
        json::parse(testing::ReadFile(out / (std::string("coco/instances_") + split + ".json")));
    ASSERT_EQ(c["categories"].size(), 80u);
    std::set<int64_t> category_ids, here;
    for (const json& cat : c["categories"]) category_ids.insert(cat["id"].get<int64_t>());
    for (const json& im : c["images"]) {
      EXPECT_TRUE(image_ids.insert(im["id"].get<int64_t>()).second) << "image id twice";
      here.insert(im["id"].get<int64_t>());
      splits_of_room[im["building"].get<std::string>() + "/" + im["room_id"].dump()].insert(split);
    }
    for (const json& a : c["annotations"]) {
      EXPECT_TRUE(annotation_ids.insert(a["id"].get<int64_t>()).second);
      EXPECT_TRUE(here.count(a["image_id"].get<int64_t>()))
          << "annotation of an image of another split";
      EXPECT_TRUE(category_ids.count(a["category_id"].get<int64_t>()));
      EXPECT_EQ(a["iscrowd"], 0);
    }
  }
  for (const auto& [room, splits] : splits_of_room) EXPECT_EQ(splits.size(), 1u) << room;
}

// The scene-graph files, read from Python as the Scene-Graph-Benchmark loaders read them
// (tests/data/sgg_check.py, h5py): their invariants hold and every image's boxes and
// relationships are its JSON's.
TEST_F(ExportTest, SceneGraphFilesLoadAsTheBenchmarkLoadsThem) {
  TempDir out;
  ExportOptions o;
  o.views = {"panoramas", "sample:2,size=128"};
  o.formats = {"sgg", "json"};
  o.split = "train=0.6,val=0.2,test=0.2";
  const ExportResult r = Export({Db()}, out.path(), o);
  const auto check = testing::RunCommand(
      "/usr/bin/python3 " + ShellQuote(std::string(SG3D_SOURCE_DIR) + "/tests/data/sgg_check.py") +
      " " + ShellQuote(out.path()) + " " + std::to_string(r.sgg_num_val));
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  EXPECT_EQ(check.out, "ok\n") << check.err;
  // A split far from its share is warned of, and only such a split.
  for (const auto& [name, share] : {std::pair<std::string, double>{"train", 0.6}, {"val", 0.2},
                                    {"test", 0.2}}) {
    const double got = static_cast<double>(r.per_split.count(name) ? r.per_split.at(name) : 0) /
                       static_cast<double>(r.views);
    const bool warned = std::any_of(r.notes.begin(), r.notes.end(), [&](const std::string& n) {
      return n.find("warning: split " + name + " holds") != std::string::npos;
    });
    EXPECT_EQ(warned, std::abs(got - share) > 0.10) << name << " " << got;
  }
  // A split the loaders do not know is refused for sgg.
  o.split = "train=0.5,holdout=0.5";
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("the sgg format knows train, val and test"),
            std::string::npos);
}

// The training-code loader (scripts/sg3d_dataset.py, numpy) sees exactly what was exported: per
// view its file, its objects in order with the query layer's visible and amodal masks for that
// camera (compared as pixel count and index sum), its crop's object and its relationships.
TEST_F(ExportTest, TheDatasetLoaderSeesWhatTheQueryLayerSays) {
  TempDir out;
  ExportOptions o;
  o.views = {"sample:2,size=96", "crops:64,every"};
  o.split = "train=0.5,test=0.5";
  const ExportResult r = Export({Db()}, out.path(), o);
  const auto dump = testing::RunCommand(
      "/usr/bin/python3 " + ShellQuote(std::string(SG3D_SOURCE_DIR) + "/scripts/sg3d_dataset.py") +
      " " + ShellQuote(out.path()) + " --dump");
  ASSERT_EQ(dump.exit_code, 0) << dump.err;
  auto db = db::Database::Open(Db(), db::Database::Mode::kReadOnly);
  query::SceneQuery q(*db);
  const auto digest = [](const Rle& rle) {
    const std::vector<uint8_t> m = DecodeMask(rle);
    int64_t n = 0, sum = 0;
    for (size_t i = 0; i < m.size(); ++i) {
      if (m[i]) ++n, sum += static_cast<int64_t>(i);
    }
    return json::array({n, sum});
  };
  std::stringstream lines(dump.out);
  std::string line;
  size_t views = 0, objects = 0, crops = 0;
  std::set<std::string> splits;
  while (std::getline(lines, line)) {
    const json seen = json::parse(line);
    const std::string stem = seen["file_name"].get<std::string>();
    const json record = json::parse(testing::ReadFile(
        (fs::path(out.path()) / "json" / (stem.substr(0, stem.size() - 4) + ".json")).string()));
    ASSERT_EQ(seen["image_id"], record["image"]["id"]);
    EXPECT_EQ(seen["split"], record["image"]["split"]);
    EXPECT_TRUE(fs::exists(fs::path(out.path()) / "images" / stem));
    splits.insert(seen["split"]);
    const query::CameraSpec spec = SpecOf(record["image"]["camera"]);
    ASSERT_EQ(seen["objects"].size(), record["objects"].size());
    for (size_t k = 0; k < seen["objects"].size(); ++k) {
      const json& a = seen["objects"][k];
      EXPECT_EQ(a["object_id"], record["objects"][k]["object_id"]);
      EXPECT_EQ(a["class"], record["objects"][k]["class"]);
      EXPECT_EQ(a["visible"], digest(q.Mask(spec, a["object_id"], query::MaskKind::kVisible)));
      EXPECT_EQ(a["amodal"], digest(q.Mask(spec, a["object_id"], query::MaskKind::kAmodal)));
      ++objects;
    }
    json triples = json::array();
    for (const json& t : record["relationships"]) {
      triples.push_back({t["subject"], t["predicate"], t["object"]});
    }
    std::sort(triples.begin(), triples.end());
    EXPECT_EQ(seen["triples"], triples);
    if (record["image"]["view"]["kind"] == "crop") {
      EXPECT_EQ(seen["centred_object"], record["image"]["view"]["object"]);
      ++crops;
    }
    ++views;
  }
  EXPECT_EQ(views, r.views);
  EXPECT_GT(crops, 0u);
  EXPECT_GT(objects, views);
  EXPECT_EQ(splits, (std::set<std::string>{"train", "test"}));
  // A view record that is not its COCO image's is refused, naming the file and the field.
  const std::string stem = (*fs::directory_iterator(fs::path(out.path()) / "json")).path().string();
  json record = json::parse(testing::ReadFile(stem));
  record["image"]["id"] = -1;
  testing::WriteFile(stem, record.dump());
  const auto bad = testing::RunCommand(
      "/usr/bin/python3 " + ShellQuote(std::string(SG3D_SOURCE_DIR) + "/scripts/sg3d_dataset.py") +
      " " + ShellQuote(out.path()));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("'image.id': expected"), std::string::npos) << bad.err;
}

// The amodal datasets' layouts, read as their loaders do (tests/data/amodal_check.py): KINS-2020's
// keys with polygons close to the masks, COCO-Amodal's regions in depth order with their
// visible and invisible masks and depth constraints.
TEST_F(ExportTest, AmodalFilesLoadAsKinsAndCocoaLoadersRead) {
  TempDir out;
  ExportOptions o;
  o.views = {"panoramas", "sample:2,size=160"};
  o.formats = {"kins", "cocoa", "coco", "json"};
  o.split = "train=0.5,test=0.5";
  const ExportResult r = Export({Db()}, out.path(), o);
  const auto check = testing::RunCommand(
      "/usr/bin/python3 " + ShellQuote(std::string(SG3D_SOURCE_DIR) + "/tests/data/amodal_check.py") +
      " " + ShellQuote(out.path()) + " train test");
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  EXPECT_EQ(check.out, "ok\n") << check.err;
  for (const char* format : {"kins", "cocoa"}) {
    EXPECT_TRUE(std::any_of(r.notes.begin(), r.notes.end(), [&](const std::string& n) {
      return n.rfind(std::string(format) + ": ", 0) == 0;
    })) << format;
  }
}

// SGG-Benchmark's COCO layout and RelTR's files, read as their loaders read them
// (tests/data/relation_coco_check.py): each image's boxes, classes and relationships are its
// JSON record's; a split RelTR does not know is refused.
TEST_F(ExportTest, RelationCocoFilesLoadAsTheirLoadersRead) {
  TempDir out;
  ExportOptions o;
  o.views = {"panoramas", "sample:2,size=128"};
  o.formats = {"sgg_coco", "reltr", "json"};
  o.split = "train=0.6,val=0.2,test=0.2";
  const ExportResult r = Export({Db()}, out.path(), o);
  const auto check = testing::RunCommand(
      "/usr/bin/python3 " +
      ShellQuote(std::string(SG3D_SOURCE_DIR) + "/tests/data/relation_coco_check.py") + " " +
      ShellQuote(out.path()) + " train val test");
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  EXPECT_EQ(check.out, "ok\n") << check.err;
  EXPECT_TRUE(std::any_of(r.notes.begin(), r.notes.end(),
                          [](const std::string& n) { return n.rfind("reltr: ", 0) == 0; }));
  o.split = "train=0.5,holdout=0.5";
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("the reltr format knows train, val and test"),
            std::string::npos);
}

// OpenPSG's panoptic scene graphs, read as its loader reads them (tests/data/psg_check.py):
// things from the objects, stuff from the mesh's structure classes, splits as the loader draws
// them, the PNG's segments equal to the records' masks. The project stage classed the walls,
// floors and ceilings (face_structure), the synthetic truth knows them: the two agree on most of
// the pixels the panoramas see.
TEST_F(ExportTest, PanopticSceneGraphsLoadAsOpenPsgReads) {
  TempDir out;
  ExportOptions o;
  o.views = {"panoramas", "sample:2,size=128"};
  o.formats = {"psg", "json"};
  o.split = "train=0.6,val=0.2,test=0.2";
  const ExportResult r = Export({Db()}, out.path(), o);
  const auto check = testing::RunCommand(
      "/usr/bin/python3 " + ShellQuote(std::string(SG3D_SOURCE_DIR) + "/tests/data/psg_check.py") +
      " " + ShellQuote(out.path()));
  ASSERT_EQ(check.exit_code, 0) << check.out << check.err;
  const int stuff = std::stoi(check.out.substr(check.out.rfind(' ') + 1));
  EXPECT_GE(stuff, static_cast<int>(2 * r.views));  // each view sees a wall and a floor at least
  EXPECT_TRUE(std::any_of(r.notes.begin(), r.notes.end(), [](const std::string& n) {
    return n.rfind("psg: ", 0) == 0 && n.find("test_image_ids holds the val and the test") !=
                                           std::string::npos;
  }));
  {  // the check sees a segment whose area is not its pixels'
    const std::string file = out.path() + "/psg/psg.json";
    json j = json::parse(testing::ReadFile(file));
    j["data"][0]["segments_info"][0]["area"] = j["data"][0]["segments_info"][0]["area"].get<int>() + 1;
    testing::WriteFile(file, j.dump());
    const auto bad = testing::RunCommand(
        "/usr/bin/python3 " +
        ShellQuote(std::string(SG3D_SOURCE_DIR) + "/tests/data/psg_check.py") + " " +
        ShellQuote(out.path()));
    EXPECT_NE(bad.exit_code, 0);
  }
  o.split = "train=0.5,holdout=0.5";
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("the psg format knows train, val and test"),
            std::string::npos);

  // Every structure class on both sides; per panorama pixel, the build's classes against the
  // truth's, where the truth has one.
  auto db = db::Database::Open(Db(), db::Database::Mode::kReadOnly);
  EXPECT_EQ(testing::Int(*db, "SELECT count(DISTINCT class) FROM face_structure "
                              "WHERE source = 'automatic'"),
            3);
  const std::string gt = dir_->path() + "/scan/gt.db";
  auto truth = db::Database::Open(gt, db::Database::Mode::kReadOnly);
  EXPECT_EQ(testing::Int(*truth, "SELECT count(DISTINCT class) FROM face_structure "
                                 "WHERE source = 'ground_truth'"),
            3);
  query::SceneQuery built(*db), known(*truth);
  int64_t agree = 0, total = 0;
  for (const db::PanoramaRow& p : db::ReadPanoramas(*db)) {
    const query::CameraSpec spec = built.StoredCamera(p.id);
    std::vector<uint8_t> mine(static_cast<size_t>(spec.width) * spec.height, 0), theirs = mine;
    auto paint = [](const std::vector<query::StuffRow>& rows, std::vector<uint8_t>* to) {
      for (const query::StuffRow& s : rows) {
        const std::vector<uint8_t> m = DecodeMask(s.mask);
        const uint8_t c = static_cast<uint8_t>(*ParseStructureClass(s.cls));
        for (size_t i = 0; i < m.size(); ++i) {
          if (m[i]) (*to)[i] = c;
        }
      }
    };
    paint(built.Stuff(spec), &mine);
    paint(known.Stuff(spec), &theirs);
    for (size_t i = 0; i < mine.size(); ++i) {
      if (theirs[i] == 0) continue;
      ++total;
      agree += mine[i] == theirs[i];
    }
  }
  ASSERT_GT(total, 0);
  EXPECT_GT(static_cast<double>(agree) / total, 0.9) << agree << " of " << total;
}

// The graph as NetworkX node-link JSON (sg3d export-graph): every node once with its layer and
// columns, every link between nodes that exist, the parent links a tree under the building
// (one parent per node), one link per stored pair, in the CLI too.
TEST_F(ExportTest, TheGraphAsNodeLinkJson) {
  TempDir out;
  const std::string path = out / "graph.json";
  const auto cli = RunSg3d("export-graph " + ShellQuote(Db()) + " --out " + ShellQuote(path));
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  const json g = json::parse(testing::ReadFile(path));
  EXPECT_EQ(g["directed"], true);
  EXPECT_EQ(g["multigraph"], false);
  auto db = db::Database::Open(Db(), db::Database::Mode::kReadOnly);
  std::map<std::string, json> nodes;
  std::map<std::string, size_t> per_layer;
  for (const json& n : g["nodes"]) {
    EXPECT_TRUE(nodes.emplace(n["id"], n).second) << n["id"];
    ++per_layer[n["layer"]];
  }
  for (const char* layer : {"building", "floor", "room", "object", "camera"}) {
    EXPECT_EQ(per_layer[layer], static_cast<size_t>(testing::Int(
                                    *db, std::string("SELECT count(*) FROM ") + layer)))
        << layer;
  }
  std::map<std::string, int> parents;
  size_t pairs = 0;
  for (const json& l : g["links"]) {
    ASSERT_TRUE(nodes.count(l["source"]) && nodes.count(l["target"])) << l.dump();
    if (l["kind"] == "parent") {
      ++parents[l["target"]];
    } else {
      ++pairs;
    }
  }
  for (const auto& [id, n] : nodes) EXPECT_EQ(parents[id], n["layer"] == "building" ? 0 : 1) << id;
  EXPECT_EQ(pairs, static_cast<size_t>(testing::Int(
                       *db, "SELECT (SELECT count(*) FROM object_pair) + (SELECT count(*) FROM "
                            "room_pair)")));
  // A node carries its row: an object's class and room, by the same ids as the database.
  const json& o = nodes.at("object:1");
  EXPECT_EQ(o["class"], testing::RunCommand("sqlite3 " + ShellQuote(Db()) +
                                            " 'SELECT class FROM object WHERE id = 1'")
                            .out.substr(0, o["class"].get<std::string>().size()));
  EXPECT_EQ(o["sg3d_id"], 1);
}

// The graph in Spark-DSG's JSON, checked as its loader reads it (io::json::readGraph at
// version 1.1.3): the header, every node once with its layer's letter in the id's top byte and
// the fields its attribute type reads, each edge's ends among the nodes, one parent per node
// below the building, one edge per stored pair, labels named by the labelspaces.
TEST_F(ExportTest, TheGraphAsSparkDsgJson) {
  TempDir out;
  const std::string path = out / "dsg.json";
  const auto cli = RunSg3d("export-graph " + ShellQuote(Db()) + " --format spark-dsg --out " +
                           ShellQuote(path));
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  const json g = json::parse(testing::ReadFile(path));
  EXPECT_EQ(g["SPARK_DSG_header"],
            json::parse(R"({"project_name":"main","version":{"major":1,"minor":1,"patch":3}})"));
  EXPECT_EQ(g["directed"], false);
  auto db = db::Database::Open(Db(), db::Database::Mode::kReadOnly);
  // Layer, partition and attribute type per letter; the fields readGraph's Visitor reads.
  const std::map<char, std::tuple<int, int, std::string>> layers = {
      {'O', {2, 0, "ObjectNodeAttributes"}},
      {'R', {4, 0, "RoomNodeAttributes"}},
      {'B', {5, 0, "SemanticNodeAttributes"}},
      {'a', {2, 'a', "AgentNodeAttributes"}}};
  const std::map<std::string, std::vector<std::string>> fields = {
      {"SemanticNodeAttributes",
       {"position", "last_update_time_ns", "is_active", "is_predicted", "metadata", "name",
        "color", "bounding_box", "semantic_label", "semantic_feature"}},
      {"AgentNodeAttributes",
       {"position", "last_update_time_ns", "is_active", "is_predicted", "metadata", "timestamp",
        "world_R_body", "external_key", "dbow_ids", "dbow_values"}}};
  std::map<uint64_t, json> nodes;
  std::map<char, size_t> per_letter;
  for (const json& n : g["nodes"]) {
    const uint64_t id = n["id"].get<uint64_t>();
    const char letter = static_cast<char>(id >> 56);
    ASSERT_TRUE(layers.count(letter)) << id;
    const auto& [layer, partition, type] = layers.at(letter);
    EXPECT_EQ(n["layer"], layer);
    EXPECT_EQ(n["partition"], partition);
    const json& a = n["attributes"];
    EXPECT_EQ(a["type"], type);
    for (const std::string& f : fields.at(letter == 'a' ? "AgentNodeAttributes"
                                                        : "SemanticNodeAttributes")) {
      EXPECT_TRUE(a.contains(f)) << type << " lacks " << f;
    }
    EXPECT_TRUE(nodes.emplace(id, n).second) << id;
    ++per_letter[letter];
  }
  EXPECT_EQ(per_letter['O'], static_cast<size_t>(testing::Int(*db, "SELECT count(*) FROM object")));
  EXPECT_EQ(per_letter['R'], static_cast<size_t>(testing::Int(*db, "SELECT count(*) FROM room")));
  EXPECT_EQ(per_letter['B'], 1u);
  EXPECT_EQ(per_letter['a'], static_cast<size_t>(testing::Int(*db, "SELECT count(*) FROM camera")));
  std::map<uint64_t, int> parents;
  size_t pairs = 0;
  for (const json& e : g["edges"]) {
    const uint64_t s = e["source"].get<uint64_t>(), t = e["target"].get<uint64_t>();
    ASSERT_TRUE(nodes.count(s) && nodes.count(t)) << e.dump();
    EXPECT_EQ(e["info"]["type"], "EdgeAttributes");
    if (e["info"]["metadata"]["kind"] == "parent") {
      ++parents[t];
    } else {
      EXPECT_EQ(s >> 56, t >> 56);  // pairs stay within a layer
      ++pairs;
    }
  }
  for (const auto& [id, n] : nodes) EXPECT_EQ(parents[id], (id >> 56) == 'B' ? 0 : 1) << id;
  EXPECT_EQ(pairs, static_cast<size_t>(testing::Int(
                       *db, "SELECT (SELECT count(*) FROM object_pair) + (SELECT count(*) FROM "
                            "room_pair)")));
  // Labels as the labelspaces name them: each object's class, each room's category.
  std::map<std::string, std::map<int64_t, std::string>> spaces;
  for (const auto& [key, pairs_of] : g["metadata"]["labelspaces"].items()) {
    for (const json& p : pairs_of) spaces[key][p[0].get<int64_t>()] = p[1];
  }
  for (const auto& [id, n] : nodes) {
    const json& a = n["attributes"];
    if ((id >> 56) == 'O') {
      EXPECT_EQ(spaces["_l2p0"][a["semantic_label"].get<int64_t>()], a["metadata"]["class"]);
      EXPECT_EQ(a["name"], a["metadata"]["class"]);
      EXPECT_EQ(a["bounding_box"]["type"], "OBB");
      EXPECT_EQ(a["bounding_box"]["dimensions"][2], a["metadata"]["obb_size_z"]);
      EXPECT_EQ(a["metadata"]["id"].get<uint64_t>(), id & ((uint64_t{1} << 56) - 1));
    } else if ((id >> 56) == 'R') {
      EXPECT_EQ(spaces["_l4p0"][a["semantic_label"].get<int64_t>()],
                a["metadata"]["scene_category"]);
    }
  }
  EXPECT_EQ(g["metadata"]["sg3d"]["floors"].size(),
            static_cast<size_t>(testing::Int(*db, "SELECT count(*) FROM floor")));
  const auto bad = RunSg3d("export-graph " + ShellQuote(Db()) + " --format dot --out " +
                           ShellQuote(path));
  EXPECT_NE(bad.exit_code, 0);
}

// Frame sets and camera lists as views: a camera at a panorama's centre takes its pixels, one
// elsewhere is refused unless rendered, and says so.
TEST_F(ExportTest, FramesAndCameraListsAsViews) {
  auto db = db::Database::Open(Db(), db::Database::Mode::kReadOnly);
  query::SceneQuery q(*db);
  const query::CameraSpec first = q.NamedCamera("pano_000");
  const Eigen::Vector3d c = first.world_from_camera.position;
  const std::string cameras = dir_->path() + "/cameras.json";
  testing::WriteFile(cameras, json::array({{{"position", {c.x(), c.y(), c.z()}},
                                            {"yaw", 30},
                                            {"projection", "pinhole"},
                                            {"fov", 80},
                                            {"width", 160},
                                            {"height", 120}},
                                           {{"position", {c.x() + 0.7, c.y(), c.z()}},
                                            {"yaw", 30},
                                            {"projection", "pinhole"},
                                            {"fov", 80},
                                            {"width", 160},
                                            {"height", 120}}})
                                  .dump());
  ExportOptions o;
  o.views = {"frames:cube6", "cameras:" + cameras};
  o.formats = {"json"};
  TempDir refused;
  const std::string e = ErrorOf([&] { Export({Db()}, refused.path(), o); });
  EXPECT_NE(e.find("cameras.json: [1]: the camera is "), std::string::npos) << e;
  EXPECT_NE(e.find(" m from the nearest panorama's centre"), std::string::npos) << e;
  EXPECT_NE(e.find("give --render"), std::string::npos) << e;
  o.render = true;
  TempDir out;
  const ExportResult r = Export({Db()}, out.path(), o);
  const size_t panoramas = static_cast<size_t>(testing::Int(*db, "SELECT count(*) FROM camera"));
  EXPECT_EQ(r.views, 6 * panoramas + 2);
  size_t cams = 0;
  for (const auto& f : fs::directory_iterator(out / "json")) {
    const json j = json::parse(testing::ReadFile(f.path().string()));
    if (j["image"]["view"]["kind"] != "camera") continue;
    ++cams;
    const bool far = j["image"]["view"]["index"] == 1;
    EXPECT_EQ(j["image"]["rendered"], far);
    EXPECT_EQ(j["image"]["width"], 160);
    const query::CameraSpec spec = SpecOf(j["image"]["camera"]);
    for (const json& a : j["objects"]) {
      EXPECT_EQ(a["segmentation"]["counts"],
                RleToString(q.Mask(spec, a["object_id"], query::MaskKind::kVisible)));
    }
  }
  EXPECT_EQ(cams, 2u);
}

// --views crops: each object's verification view, one per object in a final instance, from the
// panorama whose instance of it is largest, and the object shows in it; a bad size is refused.
TEST_F(ExportTest, CropsAreEachObjectsVerificationView) {
  TempDir out;
  ExportOptions o;
  o.views = {"crops:128"};
  o.formats = {"json"};
  const ExportResult r = Export({Db()}, out.path(), o);
  auto db = db::Database::Open(Db(), db::Database::Mode::kReadOnly);
  EXPECT_EQ(r.views, static_cast<size_t>(testing::Int(
                         *db, "SELECT count(DISTINCT p.object_id) FROM pano_instance p JOIN "
                              "object_box b ON b.id = p.object_id WHERE p.stage = 'project'")));
  size_t shown = 0;
  for (const auto& e : fs::directory_iterator(out / "json")) {
    const json j = json::parse(testing::ReadFile(e.path().string()));
    const json& v = j["image"]["view"];
    EXPECT_EQ(v["kind"], "crop");
    const int64_t best = testing::Int(
        *db, "SELECT camera_id FROM pano_instance WHERE stage = 'project' AND object_id = " +
                 v["object"].dump() + " ORDER BY area DESC, camera_id LIMIT 1");
    EXPECT_EQ(j["image"]["panorama"], testing::RunCommand(
        "sqlite3 " + ShellQuote(Db()) + " 'SELECT name FROM camera WHERE id = " +
        std::to_string(best) + "'").out.substr(0, j["image"]["panorama"].get<std::string>().size()));
    for (const json& a : j["objects"]) shown += a["object_id"] == v["object"];
  }
  EXPECT_EQ(shown, r.views);
  o.views = {"crops:8"};
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("the size must lie in [32, 4096]"), std::string::npos);
}

// crops:SIZE,every: one view per object and panorama with a final instance of it (the truth's
// instances in a gt.db), each centred on its object; the flag goes before or after the size.
TEST_F(ExportTest, CropsEveryFrameEachObjectFromEachPanoramaThatSeesIt) {
  const std::string count =
      "SELECT count(*) FROM (SELECT DISTINCT p.object_id, p.camera_id FROM pano_instance p "
      "JOIN object_box b ON b.id = p.object_id WHERE p.stage = ";
  for (const auto& [db_path, source, stage] :
       {std::tuple<std::string, std::string, std::string>{Db(), "automatic", "'project'"},
        {dir_->path() + "/scan/gt.db", "ground_truth", "'ground_truth'"}}) {
    TempDir out;
    ExportOptions o;
    o.views = {source == "automatic" ? "crops:64,every" : "crops:every,64"};
    o.formats = {"json"};
    o.source = source;
    const ExportResult r = Export({db_path}, out.path(), o);
    auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
    EXPECT_EQ(r.views, static_cast<size_t>(testing::Int(*db, count + stage + ")")));
    EXPECT_GT(r.views, static_cast<size_t>(testing::Int(
                           *db, "SELECT count(DISTINCT object_id) FROM pano_instance")));
    std::set<std::pair<std::string, int64_t>> seen;  // (panorama, object)
    size_t shown = 0;
    for (const auto& e : fs::directory_iterator(out / "json")) {
      const json j = json::parse(testing::ReadFile(e.path().string()));
      const json& v = j["image"]["view"];
      ASSERT_EQ(v["kind"], "crop");
      EXPECT_EQ(j["image"]["width"], 64);
      EXPECT_TRUE(
          seen.insert({j["image"]["panorama"].get<std::string>(), v["object"].get<int64_t>()})
              .second);
      for (const json& a : j["objects"]) shown += a["object_id"] == v["object"];
    }
    // An object whose instance is a sliver may show no pixel in the square frame; nearly all do.
    EXPECT_GE(shown, r.views * 9 / 10) << source;
  }
  ExportOptions o;
  o.views = {"crops:64,all"};
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("expected crops[:SIZE][,every]"), std::string::npos);
}

// A camera list may name stored panoramas (by name or id): each is that panorama's own view,
// the same objects and relationships as the panorama view; an unknown name is refused by name.
TEST_F(ExportTest, CameraListsTakeStoredPanoramasByNameOrId) {
  const std::string cameras = dir_->path() + "/named.json";
  testing::WriteFile(cameras, json::array({"pano_001", 1}).dump());
  ExportOptions o;
  o.views = {"panoramas", "cameras:" + cameras};
  o.formats = {"json"};
  TempDir out;
  Export({Db()}, out.path(), o);
  std::map<std::string, json> by_view;  // "<panorama>/<kind>[/<index>]" → record
  for (const auto& f : fs::directory_iterator(out / "json")) {
    const json j = json::parse(testing::ReadFile(f.path().string()));
    const json& v = j["image"]["view"];
    std::string key = j["image"]["panorama"].get<std::string>() + "/" + v["kind"].get<std::string>();
    if (v.contains("index")) key += "/" + v["index"].dump();
    by_view[key] = j;
  }
  for (const auto& [named, pano] : {std::pair<std::string, std::string>{"pano_001/camera/0", "pano_001/panorama"},
                                    {"pano_000/camera/1", "pano_000/panorama"}}) {
    ASSERT_TRUE(by_view.count(named)) << named;
    EXPECT_EQ(by_view[named]["objects"].size(), by_view[pano]["objects"].size()) << named;
    EXPECT_EQ(by_view[named]["relationships"], by_view[pano]["relationships"]) << named;
    EXPECT_EQ(by_view[named]["image"]["rendered"], false);
  }
  testing::WriteFile(cameras, json::array({"pano_001", "kitchen"}).dump());
  TempDir refused;
  const std::string e = ErrorOf([&] { Export({Db()}, refused.path(), o); });
  EXPECT_NE(e.find("named.json: [1]: "), std::string::npos) << e;
  EXPECT_NE(e.find("no camera with id or name 'kitchen'"), std::string::npos) << e;
}

// --resume redoes what is missing or cut short, keeps the rest, and ends with the same files.
TEST_F(ExportTest, ResumeRedoesOnlyWhatIsMissing) {
  TempDir out;
  ExportOptions o;
  o.views = {"sample:2,size=96"};
  o.formats = {"coco", "json", "sgg", "cocoa"};
  o.split = "train=0.5,val=0.5";
  const ExportResult first = Export({Db()}, out.path(), o);
  const std::string coco = testing::ReadFile(out / "coco/instances_train.json");
  const std::string cocoa = testing::ReadFile(out / "cocoa/train.json");
  std::vector<fs::path> records;
  for (const auto& e : fs::directory_iterator(out / "json")) records.push_back(e.path());
  std::sort(records.begin(), records.end());
  ASSERT_GE(records.size(), 4u);
  fs::remove(records[0]);  // a view whose record is gone
  const std::string stem = records[1].stem().string();
  const std::string jpg = out / ("images/" + stem + ".jpg");
  const std::string bytes = testing::ReadFile(jpg);
  testing::WriteFile(jpg, bytes.substr(0, bytes.size() / 2));  // an image cut short
  for (size_t k : {2, 3}) {  // records whose stuff was edited: no class we know, no amodal mask
    json j = json::parse(testing::ReadFile(records[k].string()));
    ASSERT_FALSE(j["stuff"].empty());
    if (k == 2) j["stuff"][0]["class"] = "roof";
    if (k == 3) j["stuff"][0].erase("amodal_segmentation");
    testing::WriteFile(records[k].string(), j.dump());
  }
  EXPECT_NE(ErrorOf([&] { Export({Db()}, out.path(), o); }).find("not empty"), std::string::npos);
  o.resume = true;
  const ExportResult again = Export({Db()}, out.path(), o);
  EXPECT_EQ(again.views, first.views);
  EXPECT_EQ(again.resumed, first.views - 4);
  EXPECT_EQ(again.relationships, first.relationships);
  EXPECT_EQ(testing::ReadFile(out / "coco/instances_train.json"), coco);
  EXPECT_EQ(testing::ReadFile(out / "cocoa/train.json"), cocoa);
  EXPECT_EQ(testing::ReadFile(jpg).size(), bytes.size());
  o.split = "train=0.4,val=0.6";  // other options: refused
  EXPECT_NE(ErrorOf([&] { Export({Db()}, out.path(), o); }).find("--resume needs the same"),
            std::string::npos);
}

// A scan without registration or vertex noise, built with a perfect simulated detector: its
// export and the export of its ground truth label the same views alike. Each true object of a
// view (200 pixels or more) has a built object of its class whose visible mask overlaps it at
// IoU >= 0.8, and the relationships between matched objects are the same triples (the camera's
// to 1 %, the stored ones, from each object's faces, to 5 %).
TEST(ExportOracle, PerfectOracleBuildExportsTheTruthsLabels) {
  TempDir dir;
  const std::string d = dir.path();
  ASSERT_EQ(RunSg3d("synth --out " + ShellQuote(d + "/scan") +
                    " --seed 4 --rooms 3 --pose-noise 0 --pose-noise-deg 0 --vertex-noise 0")
                .exit_code,
            0);
  const auto b = RunSg3d("build " + ShellQuote(d + "/scan") + " --db " + ShellQuote(d + "/b.db") +
                         " --oracle-miss 0 --oracle-confusion 0 --oracle-boundary 0 "
                         "--oracle-spurious 0");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  ExportOptions o;
  o.formats = {"json"};
  o.views = {"panoramas", "sample:3,size=320x240"};
  Export({d + "/b.db"}, d + "/built", o);
  o.source = "ground_truth";
  Export({d + "/scan/gt.db"}, d + "/truth", o);
  size_t objects = 0, matched = 0, relations = 0, same = 0, stored_relations = 0, stored_same = 0;
  for (const auto& e : fs::directory_iterator(fs::path(d) / "truth/json")) {
    const json t = json::parse(testing::ReadFile(e.path().string()));
    const std::string built_path = d + "/built/json/" + e.path().filename().string();
    ASSERT_TRUE(fs::exists(built_path)) << built_path;  // the same views, by name
    const json p = json::parse(testing::ReadFile(built_path));
    const int h = t["image"]["height"], w = t["image"]["width"];
    auto pixels = [&](const json& a) {
      return DecodeMask(RleFromString(a["segmentation"]["counts"], h, w));
    };
    std::map<int64_t, int64_t> to_built;  // true object → built object
    for (const json& a : t["objects"]) {
      if (a["area"].get<int>() < 200) continue;
      ++objects;
      const std::vector<uint8_t> m = pixels(a);
      double best = 0;
      int64_t best_id = -1;
      for (const json& c : p["objects"]) {
        if (c["class"] != a["class"]) continue;
        const std::vector<uint8_t> n = pixels(c);
        size_t both = 0, either = 0;
        for (size_t i = 0; i < m.size(); ++i) both += m[i] && n[i], either += m[i] || n[i];
        const double iou = either ? static_cast<double>(both) / either : 0.0;
        if (iou > best) best = iou, best_id = c["object_id"];
      }
      if (best >= 0.8) ++matched, to_built[a["object_id"]] = best_id;
    }
    std::set<std::tuple<int64_t, std::string, int64_t>> built;
    auto triple = [](const json& r) {
      return std::tuple<int64_t, std::string, int64_t>{r["subject"], r["predicate"], r["object"]};
    };
    for (const json& r : p["relationships"]) built.insert(triple(r));
    for (const json& r : t["relationships"]) {
      const auto [subject, predicate, object] = triple(r);
      const auto s = to_built.find(subject), ob = to_built.find(object);
      if (s == to_built.end() || ob == to_built.end()) continue;
      const bool stored = predicate == "in same room" || predicate == "larger than" ||
                          predicate == "smaller than" || predicate == "on" || predicate == "inside";
      ++(stored ? stored_relations : relations);
      (stored ? stored_same : same) += built.count({s->second, predicate, ob->second});
    }
  }
  ASSERT_GT(objects, 50u);
  EXPECT_GE(static_cast<double>(matched) / objects, 0.95) << matched << " of " << objects;
  // The camera's relations come from the views alone: the same to 1 %.
  ASSERT_GT(relations, 200u);
  EXPECT_GE(static_cast<double>(same) / relations, 0.99) << same << " of " << relations;
  // The stored ones (the truth's since CompleteTruth) come from each object's faces, which even
  // a perfect detector's build does not reproduce whole: a potted plant of 186 faces where the
  // truth has 424 is smaller than the chairs it should be larger than (most of the 19 misses
  // at seed 4, of 578 stored relations).
  ASSERT_GT(stored_relations, 200u);
  EXPECT_GE(static_cast<double>(stored_same) / stored_relations, 0.95)
      << stored_same << " of " << stored_relations;
}

// --accepted-only: the objects a person accepted (object.review), no other.
TEST_F(ExportTest, AcceptedOnlyExportsTheVerifiedObjects) {
  TempDir out;
  const std::string db_path = out / "reviewed.db";
  fs::copy_file(Db(), db_path);
  int64_t id = 0;
  {
    auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
    id = testing::Int(*db, "SELECT min(id) FROM object");
    edits::Edit e;
    e.node_type = "object", e.id = id, e.key = "review", e.value = "accepted";
    edits::ApplyEdit(*db, e);
    e.id = id + 1, e.value = "rejected";
    edits::ApplyEdit(*db, e);
  }
  ExportOptions o;
  o.formats = {"coco"};
  o.accepted_only = true;
  const ExportResult r = Export({db_path}, out / "x", o);
  const json coco = json::parse(testing::ReadFile(out / "x/coco/instances_train.json"));
  ASSERT_GT(coco["annotations"].size(), 0u);
  for (const json& a : coco["annotations"]) EXPECT_EQ(a["object_id"], id);
  EXPECT_EQ(r.objects, coco["annotations"].size());
}

TEST_F(ExportTest, GroundTruthExportsAndBadInputIsRefused) {
  TempDir out;
  ExportOptions o;
  o.source = "ground_truth";
  o.formats = {"json"};
  const ExportResult r = Export({dir_->path() + "/scan/gt.db"}, out.path(), o);
  EXPECT_GT(r.objects, 0u);
  // The truth carries the stored relations as a build does (synth completes its gt.db with the
  // attributes and relations stages).
  for (const char* p : {"in same room", "larger than", "smaller than"}) {
    EXPECT_GT(r.per_predicate.count(p) ? r.per_predicate.at(p) : 0, 0u) << p;
  }
  // A non-empty folder without --force; a build has no ground-truth objects.
  EXPECT_NE(ErrorOf([&] { Export({Db()}, out.path(), o); }).find("not empty (give --force"),
            std::string::npos);
  TempDir other;
  EXPECT_NE(ErrorOf([&] { Export({Db()}, other.path(), o); }).find("no ground_truth objects"),
            std::string::npos);
  o = {};
  o.views = {"pano"};
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("unknown view spec 'pano'"), std::string::npos);
  o.views = {"frames:paper999"};
  EXPECT_NE(ErrorOf([&] { o.Check(); }), "");
  o.views = {"cameras:/nonexistent.json"};
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("cannot open the camera list"), std::string::npos);
  o.views = {"sample:3,fov=5-20"};
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("fov must lie in [10, 150]"), std::string::npos);
  o = {};
  o.split = "train=0.5,val=0.3";
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("the shares must sum to 1"), std::string::npos);
  // A full disk (the file's temporary name leads to /dev/full, which answers every write with
  // ENOSPC): one line naming the file, and no file under its final name.
  for (const std::string part :
       {"coco/instances_train.json.part",
        "images/synthetic_building__seed_4___pano_001__pano.jpg.part.jpg"}) {
    TempDir full;
    fs::create_directories(fs::path(full / part).parent_path());
    fs::create_symlink("/dev/full", full / part);
    ExportOptions f;
    f.resume = true;  // (--force would clear the folder, and the trap with it)
    const std::string error = ErrorOf([&] { Export({Db()}, full.path(), f); });
    const std::string final_name = part.substr(0, part.find(".part"));
    EXPECT_NE(error.find(final_name), std::string::npos) << error;
    EXPECT_FALSE(fs::exists(full / final_name)) << final_name;
    EXPECT_FALSE(fs::exists(full / ".spool"));
  }
  // The CLI: one line, non-zero.
  const auto cli = RunSg3d("export " + ShellQuote(Db()) + " --out " + ShellQuote(other / "x") +
                           " --views bogus");
  EXPECT_NE(cli.exit_code, 0);
  EXPECT_EQ(testing::Lines(cli.err), 1u) << cli.err;
}

// --min-occlusion-fraction drops exactly the "occludes" below it, and nothing else.
TEST_F(ExportTest, SmallOcclusionsAreDroppedOnRequest) {
  auto relationships = [&](double min) {
    TempDir out;
    ExportOptions o;
    o.views = {"panoramas"};
    o.formats = {"json"};
    o.min_occlusion_fraction = min;
    Export({Db()}, out.path(), o);
    std::multiset<std::string> rows;
    std::vector<double> fractions;
    for (const auto& f : fs::directory_iterator(out / "json")) {
      const json view = json::parse(testing::ReadFile(f.path().string()));
      for (const json& r : view["relationships"]) {
        if (r["predicate"] == "occludes") fractions.push_back(r["fraction"]);
        if (r["predicate"] != "occludes" || r["fraction"].get<double>() >= 0.05) {
          rows.insert(f.path().filename().string() + r.dump());
        }
      }
    }
    return std::pair{rows, fractions};
  };
  const auto [all, all_fractions] = relationships(0);
  const auto [kept, kept_fractions] = relationships(0.05);
  EXPECT_EQ(kept, all);  // the same rows as the full export's, once those under 5 % are gone
  ASSERT_GT(all_fractions.size(), kept_fractions.size()) << "the building has small occlusions";
  for (double f : kept_fractions) EXPECT_GE(f, 0.05);
}

// What a user meets at the command line: unknown classes refused by name before anything is
// written; a failed export leaves nothing, so the retry needs no --force; --force replaces the
// whole earlier export (no stale split, format or image) and nothing else in the folder; the
// ground-truth hint names the truth's own database.
TEST_F(ExportTest, FailuresLeaveNothingAndForceReplacesTheWholeExport) {
  TempDir dir;
  const std::string out = dir / "x";
  ExportOptions o;
  o.formats = {"json"};
  o.classes = {"chair", "unicorn"};
  const std::string unknown = ErrorOf([&] { Export({Db()}, out, o); });
  EXPECT_NE(unknown.find("--classes: 'unicorn' is no class of"), std::string::npos) << unknown;
  EXPECT_FALSE(fs::exists(out));
  o.classes = {};
  o.source = "ground_truth";
  const std::string truth = ErrorOf([&] { Export({Db()}, out, o); });
  EXPECT_NE(truth.find("gt.db"), std::string::npos) << truth;
  EXPECT_NE(truth.find("sg3d truth"), std::string::npos) << truth;
  EXPECT_FALSE(fs::exists(out)) << "a failed export left its folder";
  // An export of three splits and two formats, then --force with one split and one format.
  o = {};
  o.views = {"panoramas", "sample:1,size=64"};
  o.formats = {"coco", "json"};
  o.split = "train=0.4,val=0.3,test=0.3";
  Export({Db()}, out, o);
  testing::WriteFile(out + "/notes.txt", "mine");
  std::set<std::string> coco_before;
  for (const auto& e : fs::directory_iterator(out + "/coco")) coco_before.insert(e.path().filename());
  ASSERT_GT(coco_before.size(), 1u);
  o.formats = {"json"};
  o.split = "train=1";
  o.views = {"sample:1,size=64"};
  const std::string refused = ErrorOf([&] { Export({Db()}, out, o); });
  EXPECT_NE(refused.find("not empty"), std::string::npos);
  o.force = true;
  const ExportResult r = Export({Db()}, out, o);
  EXPECT_FALSE(fs::exists(out + "/coco"));
  size_t images = 0, records = 0;
  for (const auto& e : fs::directory_iterator(out + "/images")) images += e.is_regular_file();
  for (const auto& e : fs::directory_iterator(out + "/json")) records += e.is_regular_file();
  EXPECT_EQ(images, r.views);
  EXPECT_EQ(records, r.views);
  EXPECT_EQ(testing::ReadFile(out + "/notes.txt"), "mine");
  // Lists take commas at the command line, --classes too.
  const std::string listed = dir / "listed";
  const auto cli = RunSg3d("export " + ShellQuote(Db()) + " --out " + ShellQuote(listed) +
                           " --views panoramas --format json,coco --classes chair,bed");
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  size_t objects = 0;
  for (const auto& e : fs::directory_iterator(listed + "/json")) {
    const json view = json::parse(testing::ReadFile(e.path().string()));
    for (const json& o : view["objects"]) {
      EXPECT_TRUE(o["class"] == "chair" || o["class"] == "bed") << o["class"];
      ++objects;
    }
  }
  EXPECT_GT(objects, 0u);
  EXPECT_TRUE(fs::exists(listed + "/coco"));
}

// The format table is the one place a format is added: a writer of a few lines, given a view at
// a time, sees exactly the views and labels the json writer writes, resumed ones included.
TEST_F(ExportTest, AThrowAwayWriterRunsEndToEnd) {
  struct Counted {
    size_t views = 0, objects = 0, relationships = 0, resumed = 0, ended = 0;
    std::set<std::string> files;
  };
  auto counted = std::make_shared<Counted>();
  class CountWriter : public ExportWriter {
   public:
    explicit CountWriter(std::shared_ptr<Counted> c) : c_(std::move(c)) {}
    void Begin(const ExportBegin& begin) override { dir_ = begin.out / "count"; }
    void View(const ExportView& v) override {
      ++c_->views, c_->objects += v.objects->size(), c_->relationships += v.relationships->size();
      c_->resumed += v.resumed;
      c_->files.insert(v.file);
      EXPECT_EQ(v.labels.size(), v.objects->size());
    }
    void End(ExportResult*) override { ++c_->ended; }

   private:
    std::shared_ptr<Counted> c_;
    fs::path dir_;
  };
  std::vector<ExportFormat> formats = DefaultExportFormats();
  formats.push_back({"count", "views and labels counted", [counted] {
                       return std::unique_ptr<ExportWriter>(new CountWriter(counted));
                     }, nullptr});
  TempDir out;
  ExportOptions o;
  o.views = {"panoramas", "sample:1,size=96"};
  o.formats = {"json", "count"};
  EXPECT_NE(ErrorOf([&] { Export({Db()}, out.path(), o); }).find("unknown format 'count' (coco, sgg, json, sgg_coco, reltr, kins, cocoa, psg)"),
            std::string::npos);
  const ExportResult r = Export({Db()}, out.path(), o, formats);
  EXPECT_EQ(counted->ended, 1u);
  EXPECT_EQ(counted->views, r.views);
  EXPECT_EQ(counted->objects, r.objects);
  EXPECT_EQ(counted->relationships, r.relationships);
  std::set<std::string> json_files;
  for (const auto& e : fs::directory_iterator(out / "json")) json_files.insert(e.path().stem());
  EXPECT_EQ(counted->files, json_files);
  // Resumed: every view from its record, with the same labels.
  *counted = {};
  o.resume = true;
  const ExportResult again = Export({Db()}, out.path(), o, formats);
  EXPECT_EQ(again.resumed, r.views);
  EXPECT_EQ(counted->resumed, r.views);
  EXPECT_EQ(counted->objects, r.objects);
  EXPECT_EQ(counted->relationships, r.relationships);
}

// ExportOptions both ways: every field of ToJson read back by FromJson; export.json holds them.
TEST(ExportOptionsJson, EveryFieldRoundTrips) {
  ExportOptions o;
  o.views = {"panoramas", "sample:3,size=64"};
  o.formats = {"sgg"};
  o.source = "ground_truth";
  o.min_score = 0.25;
  o.accepted_only = true;
  o.min_visible_pixels = 7;
  o.min_visible_fraction = 0.125;
  o.min_occlusion_fraction = 0.01;
  o.classes = {"chair", "bed"};
  o.split = "train=0.5,test=0.5";
  o.split_by = "building";
  o.seed = 9;
  o.jpeg_quality = 70;
  o.render = true;
  const ExportOptions back = ExportOptions::FromJson(o.ToJson());
  EXPECT_EQ(back.ToJson(), o.ToJson());
  EXPECT_EQ(back.views, o.views);
  EXPECT_EQ(back.formats, o.formats);
  EXPECT_EQ(back.source, o.source);
  EXPECT_EQ(back.min_score, o.min_score);
  EXPECT_EQ(back.accepted_only, o.accepted_only);
  EXPECT_EQ(back.min_visible_pixels, o.min_visible_pixels);
  EXPECT_EQ(back.min_visible_fraction, o.min_visible_fraction);
  EXPECT_EQ(back.min_occlusion_fraction, o.min_occlusion_fraction);
  EXPECT_EQ(back.classes, o.classes);
  EXPECT_EQ(back.split, o.split);
  EXPECT_EQ(back.split_by, o.split_by);
  EXPECT_EQ(back.seed, o.seed);
  EXPECT_EQ(back.jpeg_quality, o.jpeg_quality);
  EXPECT_EQ(back.render, o.render);
  // How a run writes is not what it writes.
  o.force = o.resume = true;
  EXPECT_EQ(json::parse(o.ToJson()).count("force"), 0u);
  EXPECT_NE(ErrorOf([] { ExportOptions::FromJson(R"({"seed": "one"})"); }).find("seed"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ExportOptions::FromJson("[1]"); }), "");
}

// Building names that differ only where file names cannot ("Casa Mia", "Casa_Mia") still get
// files of their own: every image listed is there, and holds its own building's pixels.
TEST_F(ExportTest, BuildingsWhoseFileNamesWouldCollideStayApart) {
  TempDir out;
  const std::string a = out / "a.db", b = out / "b.db";
  fs::copy_file(Db(), a);
  fs::copy_file(Db(), b);
  db::Database::Open(a, db::Database::Mode::kExisting)->Exec("UPDATE building SET name = 'Casa Mia'");
  db::Database::Open(b, db::Database::Mode::kExisting)->Exec("UPDATE building SET name = 'Casa_Mia'");
  ExportOptions o;
  o.formats = {"coco"};
  const ExportResult r = Export({a, b}, out / "x", o);
  const json coco = json::parse(testing::ReadFile(out / "x/coco/instances_train.json"));
  std::set<std::string> files;
  for (const json& im : coco["images"]) {
    EXPECT_TRUE(files.insert(im["file_name"].get<std::string>()).second) << im["file_name"];
    EXPECT_TRUE(fs::exists(out / ("x/images/" + im["file_name"].get<std::string>())));
  }
  EXPECT_EQ(files.size(), r.views);
  EXPECT_EQ(static_cast<size_t>(std::distance(fs::directory_iterator(out / "x/images"),
                                              fs::directory_iterator())),
            r.views);
}

}  // namespace
}  // namespace sg3d
