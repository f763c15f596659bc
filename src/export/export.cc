#include "export/export.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "export/views.h"
#include "export/writer.h"
#include "query/scene_query.h"
#include "sql/export_sql.h"
#include "util/checksum.h"
#include "util/error.h"
#include "util/file_whole.h"
#include "util/json_fields.h"
#include "util/progress.h"
#include "util/random.h"

namespace sg3d {

namespace fs = std::filesystem;
using Json = ExportJson;

const std::vector<std::string>& ExportPredicates() {
  static const std::vector<std::string> p = {
      "left of",  "right of",     "in front of", "behind",       "above", "below",
      "occludes", "in same room", "larger than", "smaller than", "on",    "inside"};
  return p;
}

const std::vector<ExportFormat>& DefaultExportFormats() {
  static const std::vector<ExportFormat> formats = {
      {"coco", "COCO instances files with amodal masks, one per split (coco/)", &MakeCocoWriter,
       nullptr, false},
      {"sgg", "the Scene-Graph-Benchmark h5 files, image_data.json and VG_100K/ (sgg/)",
       &MakeSggWriter, &CheckSggOptions, false},
      {"json", "one JSON per view: image, objects, relationships (json/)", &MakeJsonWriter, nullptr,
       true},
      {"sgg_coco",
       "SGG-Benchmark's COCO layout: <split>/_annotations.coco.json with rel_annotations, and "
       "the split's images (sgg_coco/)",
       &MakeSggCocoWriter, nullptr, false},
      {"reltr", "RelTR's and EGTR's train/val/test.json and rel.json (reltr/)", &MakeRelTrWriter,
       [](const ExportOptions& o) { CheckLoaderSplits(o, "reltr"); }, false},
      {"kins",
       "KINS-2020's amodal annotations (a_segm / i_segm polygons), one file per split (kins/)",
       &MakeKinsWriter, nullptr, false},
      {"cocoa",
       "COCO-Amodal's regions in depth order, the structure's stuff regions behind them, one "
       "file per split (cocoa/)",
       &MakeCocoaWriter, nullptr, false, true},
      {"psg",
       "OpenPSG's panoptic scene graphs: psg.json and a panoptic PNG per view, things from the "
       "objects, stuff (wall, floor, ceiling) from the mesh (psg/)",
       &MakePsgWriter, [](const ExportOptions& o) { CheckLoaderSplits(o, "psg"); }, false},
  };
  return formats;
}

void CheckLoaderSplits(const ExportOptions& options, const char* format) {
  std::stringstream parts(options.split);
  for (std::string part; std::getline(parts, part, ',');) {
    const std::string name = part.substr(0, part.find('='));
    if (name != "train" && name != "val" && name != "test") {
      Fail("--split: the ", format, " format knows train, val and test, not '", name, "'");
    }
  }
}

namespace {

// The scene-graph loaders skip Visual Genome's four corrupt image ids: no export uses them.
constexpr int64_t kCorruptVisualGenomeIds[] = {1592, 1722, 4616, 4617};

std::vector<std::pair<std::string, double>> ParseSplit(const std::string& text) {
  std::vector<std::pair<std::string, double>> out;
  std::stringstream parts(text);
  std::string part;
  double total = 0;
  while (std::getline(parts, part, ',')) {
    const size_t eq = part.find('=');
    double share = -1;
    try {
      share = eq == std::string::npos ? -1 : std::stod(part.substr(eq + 1));
    } catch (const std::exception&) {
    }
    const std::string name = part.substr(0, eq);
    if (name.empty() || !(share >= 0 && share <= 1) ||
        name.find_first_of("/\\ ") != std::string::npos) {
      Fail("--split: '", part, "': expected name=share, share in [0, 1]");
    }
    out.emplace_back(name, share);
    total += share;
  }
  if (out.empty() || std::abs(total - 1) > 1e-6) {
    Fail("--split: '", text, "': the shares must sum to 1, got ", total);
  }
  return out;
}

std::string FormatNames(const std::vector<ExportFormat>& formats) {
  std::string names;
  for (const ExportFormat& f : formats) names += (names.empty() ? "" : ", ") + f.name;
  return names;
}

// The table's entries for the chosen names, in the order they were given.
std::vector<const ExportFormat*> Chosen(const ExportOptions& o,
                                        const std::vector<ExportFormat>& formats) {
  std::vector<const ExportFormat*> out;
  for (const std::string& name : o.formats) {
    const auto it = std::find_if(formats.begin(), formats.end(),
                                 [&](const ExportFormat& f) { return f.name == name; });
    if (it == formats.end()) {
      Fail("--format: unknown format '", name, "' (", FormatNames(formats), ")");
    }
    out.push_back(&*it);
  }
  if (out.empty()) Fail("--format: give at least one format (", FormatNames(formats), ")");
  return out;
}

void CheckOptions(const ExportOptions& o, const std::vector<ExportFormat>& formats) {
  ParseViews(o.views);
  ParseSplit(o.split);
  for (const ExportFormat* f : Chosen(o, formats)) {
    if (f->check) f->check(o);
  }
  if (o.source != "automatic" && o.source != "ground_truth") {
    Fail("--source: expected automatic or ground_truth, got '", o.source, "'");
  }
  if (o.split_by != "room" && o.split_by != "building") {
    Fail("--split-by: expected room or building, got '", o.split_by, "'");
  }
  if (o.jpeg_quality < 1 || o.jpeg_quality > 100) Fail("--quality: must be 1 to 100");
  if (!(o.min_visible_fraction >= 0 && o.min_visible_fraction <= 1)) {
    Fail("--min-visible-fraction: must be in [0, 1]");
  }
  if (!(o.min_occlusion_fraction >= 0 && o.min_occlusion_fraction <= 1)) {
    Fail("--min-occlusion-fraction: must be in [0, 1]");
  }
}

// ---- One building's inputs ----------------------------------------------------------------

// An exported object, in the column order of export_objects.
struct ObjectInfo {
  std::string cls, source;
  int64_t class_id = 0, class_index = 0;
  double score = 1;
  std::optional<int64_t> room;
  std::string room_category, material, review;
};

struct BuildingInputs {
  std::string name;                       // unique across the export's databases
  std::map<int64_t, ObjectInfo> objects;  // the objects the options keep
  std::map<int64_t, std::pair<std::optional<int64_t>, std::string>> camera_room;

  // An object's 1-based sgg label and attribute (its material; 0: none).
  int LabelOf(int64_t id) const {
    const auto it = objects.find(id);
    return it == objects.end() ? 1 : static_cast<int>(it->second.class_index) + 1;
  }
  int AttributeOf(int64_t id, const std::vector<std::string>& materials) const {
    const auto it = objects.find(id);
    if (it == objects.end()) return 0;
    const auto m = std::find(materials.begin(), materials.end(), it->second.material);
    return m == materials.end() ? 0 : static_cast<int>(m - materials.begin()) + 1;
  }
};

BuildingInputs ReadBuildingInputs(db::Database& db, const std::string& path, const ExportOptions& o,
                                  std::set<std::string>* names_seen) {
  BuildingInputs b;
  // Unique across the databases as file names see it ("Casa Mia" and "Casa_Mia" are one
  // prefix): a name taken gets "_<k>" for the first k that is free.
  b.name = db::ReadBuilding(db).name;
  const std::string base = b.name;
  for (size_t k = names_seen->size(); !names_seen->insert(FileSafe(b.name)).second; ++k) {
    b.name = base;
    b.name += '_';
    b.name += std::to_string(k);
  }
  const std::set<std::string> only(o.classes.begin(), o.classes.end());
  db::Statement objects = db.Prepare(sql::kExportObjects);
  while (objects.Step()) {
    const ObjectInfo info{objects.Text(1), objects.Text(2),   objects.Int(3),
                          objects.Int(4),  objects.Double(5), objects.OptInt(6),
                          objects.Text(7), objects.Text(8),   objects.Text(9)};
    const bool source_ok = o.source == "ground_truth"
                               ? info.source == "ground_truth"
                               : (info.source == "automatic" || info.source == "manual");
    const bool review_ok = !o.accepted_only || info.review == "accepted";
    if (source_ok && review_ok && info.score >= o.min_score &&
        (only.empty() || only.count(info.cls))) {
      b.objects[objects.Int(0)] = info;
    }
  }
  if (b.objects.empty()) {
    if (o.source == "ground_truth") {
      Fail(path,
           ": no ground_truth objects to export: a built database holds predicted ones. "
           "The truth is a database of its own: SCAN/gt.db of `sg3d synth`, or what "
           "`sg3d truth SCAN` makes; export that one with --source ground_truth");
    }
    Fail(path, ": no ", o.source, " objects to export (run the project stage, or choose --source)");
  }
  db::Statement rooms = db.Prepare(sql::kExportCameraRooms);
  while (rooms.Step()) b.camera_room[rooms.Int(0)] = {rooms.OptInt(1), rooms.Text(2)};
  return b;
}

// The split of a panorama's views: what its room (or building) hashes to, the same for all of
// them.
// What a split is drawn for: the building, or its room (a panorama without one on its own).
std::string SplitKey(const ExportOptions& o, const std::string& building,
                     std::optional<int64_t> room, int64_t pano_id) {
  return o.split_by == "building" ? building
                                  : building + "/" + std::to_string(room.value_or(-pano_id));
}

std::string SplitOf(const ExportOptions& o,
                    const std::vector<std::pair<std::string, double>>& splits,
                    const std::string& building, std::optional<int64_t> room, int64_t pano_id) {
  Fnv1a64 h;
  const std::string key = SplitKey(o, building, room, pano_id);
  h.Update(&o.seed, sizeof o.seed);
  h.Update(key.data(), key.size());
  const double u = Random(h.Digest()).Uniform();  // FNV's high bits barely move: mix
  double acc = 0;
  for (const auto& [name, share] : splits) {
    acc += share;
    if (u < acc) return name;
  }
  return splits.back().first;
}

// A note for every split whose share of the views is more than 10 points from the one asked:
// views go to splits a room (or building) at a time, so a few units cannot share out evenly.
void SplitWarnings(const ExportOptions& o,
                   const std::vector<std::pair<std::string, double>>& splits, size_t units,
                   ExportResult* r) {
  if (r->views == 0) return;
  for (const auto& [name, share] : splits) {
    const auto it = r->per_split.find(name);
    const double got = it == r->per_split.end() ? 0.0 : static_cast<double>(it->second) / r->views;
    if (std::abs(got - share) <= 0.10) continue;
    char line[400];
    std::snprintf(line, sizeof line,
                  "warning: split %s holds %.0f %% of the views, %.0f %% were asked: views are "
                  "split by %s, and %zu %s%s cannot share out evenly (more %s, or another "
                  "--seed, moves it)",
                  name.c_str(), 100 * got, 100 * share, o.split_by.c_str(), units,
                  o.split_by == "building" ? "building" : "room", units == 1 ? "" : "s",
                  o.split_by == "building" ? "buildings" : "rooms or buildings");
    r->notes.push_back(line);
  }
}

// ---- One view's labels ----------------------------------------------------------------------

struct Labels {
  Json objects = Json::array(), relationships = Json::array();
  Json stuff = Json::array();  // the structure the view sees: {class, segmentation, area, bbox}
  std::vector<int> labels, attributes;  // per object, as ExportView holds them
};

Json BoxJson(int x, int y, int w, int h) { return Json::array({x, y, w, h}); }

// The view's objects (the query layer's visibility and masks for this camera, filtered by the
// options) and the relationships between them.
Labels LabelView(query::SceneQuery& q, const query::CameraSpec& spec, const BuildingInputs& b,
                 const ExportOptions& o, const std::vector<std::string>& materials,
                 bool amodal_stuff, int64_t image_id, int64_t* next_annotation) {
  Labels labels;
  std::set<int64_t> kept;
  for (const query::VisibilityRow& row : q.Visibility(spec)) {
    const auto it = b.objects.find(row.object_id);
    if (it == b.objects.end() || row.visible_pixels < o.min_visible_pixels) continue;
    if (row.amodal_pixels <= 0 ||
        static_cast<double>(row.visible_pixels) / row.amodal_pixels < o.min_visible_fraction) {
      continue;
    }
    const ObjectInfo& info = it->second;
    const Rle vis = q.Mask(spec, row.object_id, query::MaskKind::kVisible);
    const Rle amo = q.Mask(spec, row.object_id, query::MaskKind::kAmodal);
    int ax, ay, aw, ah;
    amo.BoundingBox(&ax, &ay, &aw, &ah);
    kept.insert(row.object_id);
    labels.objects.push_back(
        {{"id", (*next_annotation)++},
         {"image_id", image_id},
         {"category_id", info.class_id},
         {"segmentation", {{"size", {spec.height, spec.width}}, {"counts", RleToString(vis)}}},
         {"area", row.visible_pixels},
         {"bbox", BoxJson(row.bbox_x, row.bbox_y, row.bbox_w, row.bbox_h)},
         {"iscrowd", 0},
         {"amodal_segmentation",
          {{"size", {spec.height, spec.width}}, {"counts", RleToString(amo)}}},
         {"amodal_bbox", BoxJson(ax, ay, aw, ah)},
         {"amodal_area", row.amodal_pixels},
         {"occluded_fraction", row.occluded_fraction},
         {"truncation", row.truncated_fraction ? Json(*row.truncated_fraction) : Json()},
         {"object_id", row.object_id},
         {"class", info.cls},
         {"score", info.score},
         {"room_id", info.room ? Json(*info.room) : Json()},
         {"room_category", info.room_category.empty() ? Json() : Json(info.room_category)}});
    labels.labels.push_back(b.LabelOf(row.object_id));
    labels.attributes.push_back(b.AttributeOf(row.object_id, materials));
  }
  for (const query::StuffRow& st : q.Stuff(spec, amodal_stuff)) {
    Json stuff = {
        {"class", st.cls},
        {"segmentation", {{"size", {spec.height, spec.width}}, {"counts", RleToString(st.mask)}}},
        {"area", st.pixels},
        {"bbox", BoxJson(st.bbox_x, st.bbox_y, st.bbox_w, st.bbox_h)}};
    if (amodal_stuff) {
      stuff["amodal_segmentation"] = {{"size", {spec.height, spec.width}},
                                      {"counts", RleToString(st.amodal_mask)}};
      stuff["amodal_area"] = st.amodal_pixels;
    }
    labels.stuff.push_back(std::move(stuff));
  }
  auto relate = [&](int64_t s, const std::string& p, int64_t ob, Json extra = Json::object()) {
    Json r = {{"subject", s}, {"predicate", p}, {"object", ob}};
    for (auto& [k, v] : extra.items()) r[k] = v;
    labels.relationships.push_back(r);
  };
  // The query layer's spatial_relation rows between kept objects, one direction of each:
  // of a predicate and its inverse, both exported (left of / right of), the row whose subject
  // has the smaller id; of one exported without its inverse (occludes, on, inside), its rows.
  const std::set<std::string> exported(ExportPredicates().begin(), ExportPredicates().end());
  std::map<std::string, std::string> inverse(query::SceneQuery::Predicates().begin(),
                                             query::SceneQuery::Predicates().end());
  for (const query::RelationRow& r : q.SpatialRelation(spec)) {
    if (!exported.count(r.predicate) || !kept.count(r.subject) || !kept.count(r.object)) continue;
    if (exported.count(inverse[r.predicate]) && r.subject > r.object) continue;
    if (r.predicate == "occludes" && r.value.value_or(0) < o.min_occlusion_fraction) continue;
    Json extra = Json::object();
    if (r.predicate == "occludes" && r.value) extra["fraction"] = *r.value;
    relate(r.subject, r.predicate, r.object, extra);
  }
  return labels;
}

Json ImageRecord(int64_t id, const std::string& file, const query::CameraSpec& spec,
                 const std::string& building, const db::PanoramaRow& pano, const ViewSource& v,
                 const std::pair<std::optional<int64_t>, std::string>& room,
                 const std::string& split) {
  Json camera = {{"projection", spec.panorama ? "equirectangular" : "pinhole"},
                 {"width", spec.width},
                 {"height", spec.height},
                 {"world_from_camera", PoseJson(spec.world_from_camera)}};
  if (!spec.panorama) {
    camera["intrinsics"] = {{"fx", spec.fx}, {"fy", spec.fy}, {"cx", spec.cx}, {"cy", spec.cy}};
    const Distortion& d = spec.distortion;
    if (d.Any()) {  // OpenCV's lens, as the image was taken (an `images` view)
      for (auto [key, value] :
           {std::pair{"k1", d.k1}, {"k2", d.k2}, {"p1", d.p1}, {"p2", d.p2}, {"k3", d.k3}}) {
        camera["intrinsics"][key] = value;
      }
    }
  }
  return {{"id", id},
          {"file_name", file + ".jpg"},
          {"width", spec.width},
          {"height", spec.height},
          {"building", building},
          {"panorama", pano.name},
          {"view", v.view},
          {"camera", camera},
          {"room_id", room.first ? Json(*room.first) : Json()},
          {"room_category", room.second.empty() ? Json() : Json(room.second)},
          {"split", split},
          {"rendered", v.render}};
}

// --resume: the view's record and whole image from an earlier run, if both are there.
std::optional<Json> EarlierRecord(const fs::path& out, const std::string& file,
                                  bool amodal_stuff) {
  const fs::path record = out / "json" / (file + ".json");
  if (!fs::exists(record) || !JpegComplete(out / "images" / (file + ".jpg"))) return std::nullopt;
  std::ifstream in(record);
  Json j = Json::parse(in, json_fields::DepthLimit<Json>(record.string()), false);
  if (!j.is_object() || !j.contains("image") || !j.contains("objects") ||
      !j.contains("relationships")) {
    return std::nullopt;
  }
  // Its stuff as LabelView writes it, or the view is made again (a record cut or edited by hand
  // must not reach the writers, which index these fields).
  if (j.contains("stuff")) {
    auto mask = [](const Json& m) {
      return m.is_object() && m.contains("counts") && m["counts"].is_string() &&
             m.contains("size") && m["size"].is_array() && m["size"].size() == 2 &&
             m["size"][0].is_number_integer() && m["size"][1].is_number_integer();
    };
    if (!j["stuff"].is_array()) return std::nullopt;
    for (const Json& st : j["stuff"]) {
      if (!st.is_object() || !st.contains("class") || !st["class"].is_string() ||
          !ParseStructureClass(st["class"].get<std::string>()) || !st.contains("segmentation") ||
          !mask(st["segmentation"]) || !st.contains("area") || !st["area"].is_number_integer() ||
          !st.contains("bbox") || !st["bbox"].is_array() || st["bbox"].size() != 4) {
        return std::nullopt;
      }
      if (amodal_stuff && (!st.contains("amodal_segmentation") ||
                           !mask(st["amodal_segmentation"]) || !st.contains("amodal_area") ||
                           !st["amodal_area"].is_number_integer())) {
        return std::nullopt;
      }
    }
  }
  return j;
}

// ---- The export's folder --------------------------------------------------------------------

// What an export writes into its folder: export.json, images/, one folder per format and the
// spool. --force and a failed export remove these, and only these: a folder given by mistake
// keeps whatever else it holds.
void RemoveExport(const fs::path& out, const std::vector<ExportFormat>& formats) {
  std::error_code ec;
  fs::remove(out / "export.json", ec);
  for (const char* d : {"images", ".spool"}) fs::remove_all(out / d, ec);
  for (const ExportFormat& f : formats) fs::remove_all(out / f.name, ec);
}

// Refuses a folder it may not write into, makes it, writes export.json.
void PrepareFolder(const fs::path& out, const ExportOptions& o, const Json& made_with,
                   bool resumable, const std::vector<ExportFormat>& formats) {
  const fs::path made_with_path = out / "export.json";
  if (o.resume) {
    if (!resumable) Fail("--resume: needs the json format (its records are what it resumes from)");
    if (fs::exists(made_with_path)) {
      std::ifstream in(made_with_path);
      std::stringstream text;
      text << in.rdbuf();
      if (Json::parse(text.str(), nullptr, false) != made_with) {
        Fail(made_with_path.string(),
             ": the folder was exported with other options or databases; --resume needs the "
             "same");
      }
    }
  } else if (fs::exists(out) && !fs::is_empty(out)) {
    if (!o.force) {
      Fail(out.string(),
           ": not empty (give --force to replace the export in it, or --resume to "
           "continue it)");
    }
    RemoveExport(out, formats);  // the earlier export goes whole: no stale split or image stays
  }
  fs::create_directories(out / "images");
}

// The spool folder, there for the export's length: it goes whether the export succeeds or not.
struct SpoolFolder {
  fs::path dir;
  explicit SpoolFolder(fs::path d) : dir(std::move(d)) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~SpoolFolder() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

// What every database shares: the class list and the materials, from the first.
void ReadVocabularies(const std::string& path, ExportBegin* begin) {
  auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
  db::Statement m = db->Prepare(sql::kExportMaterials);
  while (m.Step()) begin->materials.push_back(m.Text(0));
  db::Statement c = db->Prepare(sql::kExportCategories);
  begin->categories = Json::array();
  while (c.Step()) {
    begin->categories.push_back(
        {{"id", c.Int(0)}, {"name", c.Text(1)}, {"supercategory", c.Text(2)}});
  }
}

// The running state of one export across its databases.
struct Run {
  const ExportOptions& options;
  fs::path out;
  const ExportBegin& begin;
  std::vector<std::unique_ptr<ExportWriter>>& writers;
  ExportResult result;
  int64_t next_image = 1, next_annotation = 1;
  std::set<std::string> units;  // the rooms or buildings the splits were drawn for
  bool amodal_stuff = false;     // a chosen format needs the stuff's amodal masks

  // Hands a view to every writer and counts it.
  void Emit(const std::string& split, const std::string& file, const Json& image,
            const Json& objects, const Json& relationships, const Json& stuff,
            std::vector<int> labels, std::vector<int> attributes, bool resumed) {
    const ExportView view{split,
                          file,
                          &image,
                          &objects,
                          &relationships,
                          &stuff,
                          std::move(labels),
                          std::move(attributes),
                          resumed};
    for (auto& w : writers) w->View(view);
    for (const Json& r : relationships) ++result.per_predicate[r["predicate"].get<std::string>()];
    result.relationships += relationships.size();
    result.objects += objects.size();
    ++result.views;
    result.resumed += resumed ? 1 : 0;
    ++result.per_split[split];
  }

  // A view taken from an earlier run's record.
  void Resume(const Json& j, const std::string& split, const std::string& file,
              const BuildingInputs& b) {
    next_image = std::max(next_image, j["image"]["id"].get<int64_t>() + 1);
    std::vector<int> labels, attributes;
    for (const Json& a : j["objects"]) {
      next_annotation = std::max(next_annotation, a["id"].get<int64_t>() + 1);
      const int64_t id = a["object_id"].get<int64_t>();
      labels.push_back(b.LabelOf(id));
      attributes.push_back(b.AttributeOf(id, begin.materials));
    }
    // A record an sg3d before the stuff labels wrote has none.
    static const Json kNone = Json::array();
    Emit(split, file, j["image"], j["objects"], j["relationships"],
         j.contains("stuff") ? j["stuff"] : kNone, std::move(labels), std::move(attributes), true);
  }

  int64_t NextImageId() {
    while (std::count(std::begin(kCorruptVisualGenomeIds), std::end(kCorruptVisualGenomeIds),
                      next_image)) {
      ++next_image;
    }
    return next_image++;
  }

  void Building(const std::string& path, const ViewSpecs& specs,
                const std::vector<std::pair<std::string, double>>& splits,
                std::set<std::string>* names_seen);
};

void Run::Building(const std::string& path, const ViewSpecs& specs,
                   const std::vector<std::pair<std::string, double>>& splits,
                   std::set<std::string>* names_seen) {
  auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
  const BuildingInputs b = ReadBuildingInputs(*db, path, options, names_seen);
  query::SceneQuery q(*db);
  const std::vector<db::PanoramaRow> panoramas = db::ReadPanoramas(*db);
  const CameraOwners owners = AssignCameras(*db, specs, panoramas, options.render);
  std::unique_ptr<Mesh> mesh;
  std::unique_ptr<RaycastScene> scene;
  if (owners.any_rendered()) {
    mesh = std::make_unique<Mesh>(db::ReadMesh(*db));
    scene = std::make_unique<RaycastScene>(*mesh);
  }
  // crops: each kept object's verification view, on the camera whose final instance of it is
  // largest (a panorama where one has an instance of it, else a posed pinhole image), or
  // (every) on each camera with one (an object without one, or without a box, has none).
  std::map<int64_t, std::vector<ObjectCrop>> crops;  // camera id → its objects
  if (specs.crops) {
    db::Statement c = db->Prepare(specs.crops_every ? sql::kExportCropsEvery : sql::kExportCrops);
    while (c.Step()) {
      if (!b.objects.count(c.Int(0))) continue;
      crops[c.Int(1)].push_back(
          {c.Int(0), Eigen::AlignedBox3d(Eigen::Vector3d(c.Double(2), c.Double(3), c.Double(4)),
                                         Eigen::Vector3d(c.Double(5), c.Double(6), c.Double(7)))});
    }
  }
  size_t ncrops = 0;  // the panoramas' (a pinhole camera's are among its views below)
  for (const db::PanoramaRow& p : panoramas) {
    if (auto it = crops.find(p.id); it != crops.end()) ncrops += it->second.size();
  }
  // The posed pinhole cameras' views: with `images`, each one's own image; with `crops`, the
  // tiles of it centred on the objects it holds the crops of.
  std::vector<std::pair<db::PanoramaRow, std::vector<ViewSource>>> images;
  size_t nimage_views = 0;
  for (db::PanoramaRow& c : db::ReadCameraImages(*db)) {
    if (!c.pinhole) continue;
    std::vector<ViewSource> views;
    const Pose pose = c.refined.value_or(c.world_from_camera);
    if (specs.images)
      views.push_back({"image", q.StoredCamera(c.id), {{"kind", "image"}}, std::nullopt});
    auto it = crops.find(c.id);
    if (it != crops.end()) {
      for (ViewSource& v : ImageCropViews(*c.pinhole, pose, it->second))
        views.push_back(std::move(v));
    }
    if (views.empty()) continue;
    nimage_views += views.size();
    images.emplace_back(std::move(c), std::move(views));
  }
  Progress progress(
      "export", "views",
      panoramas.size() * specs.PerPanorama() + specs.cameras.size() + ncrops + nimage_views);
  // The views of one camera: its own image and what is sampled from it, each labelled.
  auto emit = [&](const db::PanoramaRow& pano, const Pose& pose,
                  const std::vector<ViewSource>& views) {
    const auto& room = b.camera_room.at(pano.id);
    const std::string split = SplitOf(options, splits, b.name, room.first, pano.id);
    units.insert(SplitKey(options, b.name, room.first, pano.id));
    const ViewPixels pixels(pano, pose, views, mesh.get(), scene.get());
    for (const ViewSource& v : views) {
      const std::string file = FileSafe(b.name) + "__" + FileSafe(pano.name) + "__" + v.name;
      if (options.resume) {
        if (const std::optional<Json> j = EarlierRecord(out, file, amodal_stuff)) {
          Resume(*j, split, file, b);
          progress.Add();
          continue;
        }
      }
      pixels.Write(v, out / "images" / (file + ".jpg"), options.jpeg_quality);
      const int64_t image_id = NextImageId();
      Labels labels = LabelView(q, v.spec, b, options, begin.materials, amodal_stuff, image_id,
                                &next_annotation);
      const Json image = ImageRecord(image_id, file, v.spec, b.name, pano, v, room, split);
      Emit(split, file, image, labels.objects, labels.relationships, labels.stuff,
           std::move(labels.labels), std::move(labels.attributes), false);
      progress.Add();
    }
  };
  for (size_t index = 0; index < panoramas.size(); ++index) {
    const db::PanoramaRow& pano = panoramas[index];
    const Pose pose = pano.refined.value_or(pano.world_from_camera);
    emit(pano, pose,
         ListViews(specs, owners, pano, index, pose,
                   specs.panoramas ? q.StoredCamera(pano.id) : query::CameraSpec{}, b.name,
                   crops[pano.id]));
  }
  // A pinhole camera's views are its own image and tiles of it, through its own lens, from
  // its refined pose.
  for (const auto& [cam, views] : images)
    emit(cam, cam.refined.value_or(cam.world_from_camera), views);
}

}  // namespace

void ExportOptions::Check() const { CheckOptions(*this, DefaultExportFormats()); }

std::string ExportOptions::ToJson() const {
  return Json{{"views", views},
              {"formats", formats},
              {"source", source},
              {"min_score", min_score},
              {"accepted_only", accepted_only},
              {"min_visible_pixels", min_visible_pixels},
              {"min_visible_fraction", min_visible_fraction},
              {"min_occlusion_fraction", min_occlusion_fraction},
              {"classes", classes},
              {"split", split},
              {"split_by", split_by},
              {"seed", seed},
              {"render", render},
              {"jpeg_quality", jpeg_quality}}
      .dump();
}

ExportOptions ExportOptions::FromJson(const std::string& text) {
  const json_fields::OptionsJson j("export options", text);
  ExportOptions o;
  j.Get("views", &o.views);
  j.Get("formats", &o.formats);
  j.Get("source", &o.source);
  j.Get("min_score", &o.min_score);
  j.Get("accepted_only", &o.accepted_only);
  j.Get("min_visible_pixels", &o.min_visible_pixels);
  j.Get("min_visible_fraction", &o.min_visible_fraction);
  j.Get("min_occlusion_fraction", &o.min_occlusion_fraction);
  j.Get("classes", &o.classes);
  j.Get("split", &o.split);
  j.Get("split_by", &o.split_by);
  j.Get("seed", &o.seed);
  j.Get("render", &o.render);
  j.Get("jpeg_quality", &o.jpeg_quality);
  return o;
}

ExportResult Export(const std::vector<std::string>& databases, const std::string& out_text,
                    const ExportOptions& options, const std::vector<ExportFormat>& formats) {
  CheckOptions(options, formats);
  if (databases.empty()) Fail("export: give at least one database");
  const fs::path out(out_text);
  const ViewSpecs specs = ParseViews(options.views);
  const auto splits = ParseSplit(options.split);
  const std::vector<const ExportFormat*> chosen = Chosen(options, formats);
  // What the folder was made with: a resumed export must use the same.
  Json made_with = Json::parse(options.ToJson());
  made_with["databases"] = databases;
  std::vector<std::unique_ptr<ExportWriter>> writers;
  ExportBegin begin;
  begin.out = out;
  for (const auto& [name, share] : splits) begin.splits.push_back(name);
  ReadVocabularies(databases.front(), &begin);
  for (const std::string& c : options.classes) {
    if (std::none_of(begin.categories.begin(), begin.categories.end(),
                     [&](const Json& k) { return k["name"] == c; })) {
      Fail("--classes: '", c, "' is no class of ", databases.front(),
           " (its classes are COCO's 80, e.g. 'chair', 'dining table', 'potted plant')");
    }
  }
  const bool existed = fs::exists(out);
  PrepareFolder(
      out, options, made_with,
      std::any_of(chosen.begin(), chosen.end(), [](const ExportFormat* f) { return f->resumable; }),
      formats);
  // A failed export leaves nothing of itself (a resumed one keeps what it had: that is what
  // --resume continues from).
  Run run{options, out, begin, writers, {}};
  run.amodal_stuff = std::any_of(chosen.begin(), chosen.end(),
                                 [](const ExportFormat* f) { return f->amodal_stuff; });
  try {
    const SpoolFolder spool(out / ".spool");
    begin.spool = spool.dir;
    for (const ExportFormat* f : chosen) {
      writers.push_back(f->make());
      writers.back()->Begin(begin);
    }
    WriteFileWhole((out / "export.json").string(), made_with.dump(1) + "\n");
    std::set<std::string> names_seen;
    for (const std::string& path : databases) run.Building(path, specs, splits, &names_seen);
    for (auto& w : writers) w->End(&run.result);
  } catch (...) {
    writers.clear();  // their open files closed first
    if (!options.resume) {
      std::error_code ec;
      RemoveExport(out, formats);
      if (!existed && fs::is_empty(out, ec)) fs::remove(out, ec);
    }
    throw;
  }
  SplitWarnings(options, splits, run.units.size(), &run.result);
  return run.result;
}

}  // namespace sg3d
