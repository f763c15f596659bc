#include "export/export.h"

#include <hdf5.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "framing/frame_sampler.h"
#include "framing/frame_set.h"
#include "framing/image_io.h"
#include "query/camera_spec.h"
#include "query/scene_query.h"
#include "raycast/raycast_scene.h"
#include "sql/export_sql.h"
#include "util/checksum.h"
#include "util/error.h"
#include "util/file_whole.h"
#include "util/progress.h"
#include "util/random.h"

namespace sg3d {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

const std::vector<std::string>& ExportPredicates() {
  static const std::vector<std::string> p = {
      "left of", "right of", "in front of",  "behind",      "above",
      "below",   "occludes", "in same room", "larger than", "smaller than"};
  return p;
}

query::CameraSpec FrameCamera(const Pose& pose, const FrameSpec& f) {
  query::CameraSpec spec;
  spec.world_from_camera.position = pose.position;
  spec.world_from_camera.rotation =
      Eigen::Quaterniond(pose.rotation.toRotationMatrix() * f.PanoFromFrame()).normalized();
  const PinholeModel m = f.Model();
  spec.width = spec.height = f.size;
  spec.fx = m.fx(), spec.fy = m.fy(), spec.cx = m.cx(), spec.cy = m.cy();
  return spec;
}

namespace {

struct Sample {
  int n = 0;
  double fov_lo = 60, fov_hi = 90, pitch_lo = -15, pitch_hi = 15;
  int size = 512;    // width, px
  int height = 512;  // px: a square view unless size=WxH
  uint64_t seed = 1;
};

struct Views {
  bool panoramas = false;
  std::vector<Sample> samples;
  std::vector<std::pair<std::string, std::vector<FrameSpec>>> frame_sets;  // name, frames
  std::vector<query::CameraSpec> cameras;                                  // from cameras:FILE
  std::string cameras_file;
};

std::pair<double, double> Range(const std::string& v, const std::string& spec) {
  const size_t dash = v.find('-', 1);
  try {
    if (dash == std::string::npos) {
      const double x = std::stod(v);
      return {x, x};
    }
    return {std::stod(v.substr(0, dash)), std::stod(v.substr(dash + 1))};
  } catch (const std::exception&) {
    Fail("--views: '", spec, "': '", v, "' is not a number or a range A-B");
  }
}

Views ParseViews(const std::vector<std::string>& specs) {
  Views out;
  for (const std::string& spec : specs) {
    if (spec == "panoramas") {
      out.panoramas = true;
      continue;
    }
    if (spec.rfind("frames:", 0) == 0) {
      out.frame_sets.emplace_back(spec.substr(7), MakeFrameSet(spec.substr(7)));
      continue;
    }
    if (spec.rfind("cameras:", 0) == 0) {
      out.cameras_file = spec.substr(8);
      std::ifstream in(out.cameras_file);
      if (!in) Fail("--views: ", out.cameras_file, ": cannot open the camera list");
      nlohmann::json list;
      try {
        list = nlohmann::json::parse(in);
      } catch (const nlohmann::json::exception& e) {
        Fail(out.cameras_file, ": not valid JSON: ", e.what());
      }
      if (!list.is_array()) Fail(out.cameras_file, ": expected a JSON list of cameras");
      for (size_t i = 0; i < list.size(); ++i) {
        try {
          out.cameras.push_back(query::CameraFromJson(list[i].dump()));
        } catch (const Error& e) {
          Fail(out.cameras_file, ": [", i, "]: ", e.what());
        }
      }
      continue;
    }
    if (spec.rfind("sample:", 0) != 0) {
      Fail("--views: unknown view spec '", spec,
           "' (expected panoramas, frames:SET, sample:N[,fov=A-B][,pitch=A-B][,size=S][,seed=K] "
           "or cameras:FILE)");
    }
    std::stringstream parts(spec.substr(7));
    std::string part;
    Sample s;
    bool first = true;
    while (std::getline(parts, part, ',')) {
      if (first) {
        first = false;
        try {
          s.n = std::stoi(part);
        } catch (const std::exception&) {
          s.n = -1;
        }
        if (s.n < 1 || s.n > 1000) {
          Fail("--views: '", spec, "': N must be a count from 1 to 1000");
        }
        continue;
      }
      const size_t eq = part.find('=');
      const std::string key = part.substr(0, eq),
                        value = eq == std::string::npos ? "" : part.substr(eq + 1);
      if (key == "fov") {
        std::tie(s.fov_lo, s.fov_hi) = Range(value, spec);
      } else if (key == "pitch") {
        std::tie(s.pitch_lo, s.pitch_hi) = Range(value, spec);
      } else if (key == "size") {
        const size_t x = value.find('x');
        s.size = static_cast<int>(Range(value.substr(0, x), spec).first);
        s.height = x == std::string::npos
                       ? s.size
                       : static_cast<int>(Range(value.substr(x + 1), spec).first);
      } else if (key == "seed") {
        s.seed = static_cast<uint64_t>(Range(value, spec).first);
      } else {
        Fail("--views: '", spec, "': unknown key '", key, "' (fov, pitch, size, seed)");
      }
    }
    if (!(s.fov_lo >= 10 && s.fov_hi <= 150 && s.fov_lo <= s.fov_hi)) {
      Fail("--views: '", spec, "': fov must lie in [10, 150] degrees, low to high");
    }
    if (!(s.pitch_lo >= -80 && s.pitch_hi <= 80 && s.pitch_lo <= s.pitch_hi)) {
      Fail("--views: '", spec, "': pitch must lie in [-80, 80] degrees, low to high");
    }
    if (s.size < 16 || s.size > 4096 || s.height < 16 || s.height > 4096) {
      Fail("--views: '", spec, "': size must be S or WxH, 16 to 4096 px");
    }
    out.samples.push_back(s);
  }
  return out;
}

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

// A name for files: letters, digits, '-' and '_' kept, everything else '_'.
std::string FileSafe(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
  return out;
}

void WriteWhole(const fs::path& path, const std::string& text) {
  WriteFileWhole(path.string(), text);
}

// A JPEG written whole: it ends with the end-of-image marker.
bool JpegComplete(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in || in.tellg() < 4) return false;
  in.seekg(-2, std::ios::end);
  char tail[2];
  in.read(tail, 2);
  return in && static_cast<unsigned char>(tail[0]) == 0xFF &&
         static_cast<unsigned char>(tail[1]) == 0xD9;
}

void WriteImageWhole(const Image8& image, const fs::path& path, int quality) {
  const fs::path tmp = path.string() + ".part.jpg";
  try {
    WriteColorImage(image, tmp.string(), quality);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, path);
}

Json PoseJson(const Pose& p) {
  const Eigen::Quaterniond& q = p.rotation;
  return {{"position", {p.position.x(), p.position.y(), p.position.z()}},
          {"rotation", {q.w(), q.x(), q.y(), q.z()}}};
}

// "s<k>", "c<k>": a view's name within its panorama (appending avoids a GCC 12 false
// -Wrestrict on "s" + std::string).
std::string ViewName(size_t k, const char* prefix = "s") {
  std::string name = prefix;
  name += std::to_string(k);
  return name;
}

// Unit ray through pixel (x, y) (continuous) of any camera, in its frame.
Eigen::Vector3d CameraRay(const query::CameraSpec& c, double x, double y) {
  return c.panorama ? c.Panorama().PixelToRay(x, y) : c.Pinhole().PixelToRay(x, y);
}

// Any camera at a panorama's centre: each pixel bilinearly from the panorama along its ray.
void ResampleFromPanorama(const Image8& pano, const Pose& pano_pose, const query::CameraSpec& c,
                          Image8* out) {
  out->Resize(c.width, c.height, 3);
  const EquirectangularModel model(pano.width, pano.height);
  const Eigen::Matrix3d r = pano_pose.rotation.toRotationMatrix().transpose() *
                            c.world_from_camera.rotation.toRotationMatrix();
  tbb::parallel_for(0, c.height, [&](int y) {
    for (int x = 0; x < c.width; ++x) {
      const Eigen::Vector2d p = model.RayToPixel(r * CameraRay(c, x + 0.5, y + 0.5));
      const double fx = p.x() - 0.5, fy = std::clamp(p.y() - 0.5, 0.0, pano.height - 1.0);
      const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
      const double ax = fx - x0, ay = fy - y0;
      // The seam wraps; the poles clamp.
      const int u0 = ((x0 % pano.width) + pano.width) % pano.width;
      const int u1 = u0 + 1 == pano.width ? 0 : u0 + 1;
      const int v1 = std::min(y0 + 1, pano.height - 1);
      const uint8_t *a = &pano.at(u0, y0), *b = &pano.at(u1, y0);
      const uint8_t *d = &pano.at(u0, v1), *e = &pano.at(u1, v1);
      uint8_t* o = &out->at(x, y);
      for (int ch = 0; ch < 3; ++ch) {
        const double value =
            (1 - ay) * ((1 - ax) * a[ch] + ax * b[ch]) + ay * ((1 - ax) * d[ch] + ax * e[ch]);
        o[ch] = static_cast<uint8_t>(value + 0.5);
      }
    }
  });
}

// The mesh's own colours seen by a camera (first hits; grey by the facing angle where the mesh
// has none; black where no surface is).
void RenderMesh(const Mesh& mesh, const RaycastScene& scene, const query::CameraSpec& c,
                Image8* out) {
  out->Resize(c.width, c.height, 3);
  std::vector<RayHit> hits(static_cast<size_t>(c.width) * c.height);
  if (c.panorama) {
    scene.FirstHitsImage(c.world_from_camera, c.Panorama(), hits.data());
  } else {
    scene.FirstHitsImage(c.world_from_camera, c.Pinhole(), hits.data());
  }
  const bool colours = !mesh.vertex_colors.empty();
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      const RayHit& h = hits[static_cast<size_t>(y) * c.width + x];
      for (int ch = 0; ch < 3; ++ch) out->at(x, y, ch) = 0;
      if (h.face == kInvalidFace) continue;
      if (colours) {
        const uint32_t* v = &mesh.faces[3 * h.face];
        for (int ch = 0; ch < 3; ++ch) {
          // Stored r, g, b; images are b, g, r.
          const double value = (1 - h.u - h.v) * mesh.vertex_colors[3 * v[0] + 2 - ch] +
                               h.u * mesh.vertex_colors[3 * v[1] + 2 - ch] +
                               h.v * mesh.vertex_colors[3 * v[2] + 2 - ch];
          out->at(x, y, ch) = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
        }
      } else {
        const Eigen::Vector3d d = c.world_from_camera.rotation * CameraRay(c, x + 0.5, y + 0.5);
        const double shade = 60 + 160 * std::abs(mesh.FaceNormal(h.face).dot(d));
        for (int ch = 0; ch < 3; ++ch) out->at(x, y, ch) = static_cast<uint8_t>(shade);
      }
    }
  }
}

Json BoxJson(int x, int y, int w, int h) { return Json::array({x, y, w, h}); }

struct ObjectInfo {
  std::string cls, source;
  int64_t class_id = 0, class_index = 0;
  std::string material;
  double score = 1;
  std::optional<int64_t> room;
  std::string room_category;
};

// A view as the scene-graph files hold it: boxes (x, y, w, h px) with 1-based labels and
// attributes, relationships between its boxes with 1-based predicates.
struct SggImage {
  int64_t id = 0;
  int width = 0, height = 0;
  std::string split, file;
  std::vector<std::array<int, 4>> boxes;
  std::vector<int> labels, attributes;
  std::vector<std::array<int, 3>> relationships;  // subject box, object box, predicate
  std::map<int64_t, int> box_of;                  // object id → its box

  void AddBox(int64_t object_id, const std::array<int, 4>& box, int label, int attribute) {
    box_of[object_id] = static_cast<int>(boxes.size());
    boxes.push_back(box);
    labels.push_back(label);
    attributes.push_back(attribute);
  }
  void AddRelationship(int64_t subject, const std::string& predicate, int64_t object) {
    const auto& p = ExportPredicates();
    const int id = static_cast<int>(std::find(p.begin(), p.end(), predicate) - p.begin()) + 1;
    relationships.push_back({box_of.at(subject), box_of.at(object), id});
  }
  Json ToJson() const {
    return {{"id", id},
            {"width", width},
            {"height", height},
            {"split", split},
            {"file", file},
            {"boxes", boxes},
            {"labels", labels},
            {"attributes", attributes},
            {"relationships", relationships}};
  }
  static SggImage FromJson(const Json& j) {
    SggImage im;
    im.id = j["id"], im.width = j["width"], im.height = j["height"];
    im.split = j["split"], im.file = j["file"];
    im.boxes = j["boxes"].get<std::vector<std::array<int, 4>>>();
    im.labels = j["labels"].get<std::vector<int>>();
    im.attributes = j["attributes"].get<std::vector<int>>();
    im.relationships = j["relationships"].get<std::vector<std::array<int, 3>>>();
    return im;
  }
};

// Records written one JSON line each to a file under the output's .spool/ as the views are
// made, and read back once at the end: memory stays flat in the number of views.
class Spool {
 public:
  explicit Spool(fs::path path) : path_(std::move(path)), out_(path_, std::ios::binary) {
    if (!out_) Fail(path_.string(), ": cannot create the spool file");
  }
  void Add(const Json& record) {
    out_ << record.dump() << '\n';
    if (!out_) Fail(path_.string(), ": write failed (disk full?)");
    ++count_;
  }
  // Calls f(record) for each record, in order.
  template <typename F>
  void ForEach(F&& f) {
    out_.flush();
    if (!out_) Fail(path_.string(), ": write failed (disk full?)");
    std::ifstream in(path_, std::ios::binary);
    std::string line;
    while (std::getline(in, line)) f(Json::parse(line));
  }
  // The records as the elements of a JSON array, appended to `to`.
  void CopyAsArray(std::ostream& to) {
    bool first = true;
    out_.flush();
    std::ifstream in(path_, std::ios::binary);
    std::string line;
    while (std::getline(in, line)) {
      if (!first) to << ',';
      to << line;
      first = false;
    }
  }
  size_t size() const { return count_; }

 private:
  fs::path path_;
  std::ofstream out_;
  size_t count_ = 0;
};

// The spools of one kind of record, one per split.
class Spools {
 public:
  Spools(fs::path dir, std::string kind) : dir_(std::move(dir)), kind_(std::move(kind)) {}
  Spool& operator[](const std::string& split) {
    auto& s = spools_[split];
    if (!s) s = std::make_unique<Spool>(dir_ / (kind_ + "_" + split + ".jsonl"));
    return *s;
  }
  bool has(const std::string& split) const { return spools_.count(split) > 0; }

 private:
  fs::path dir_;
  std::string kind_;
  std::map<std::string, std::unique_ptr<Spool>> spools_;
};

// Writes the Scene-Graph-Benchmark files (sgg/, docs/EXPORT.md): VG-SGG-with-attri.h5,
// VG-SGG-dicts-with-attri.json, image_data.json, with the images linked as VG_100K/<id>.jpg.
// `boxes` and `relationships`: the totals over the spooled images (the datasets' sizes).
void WriteSgg(Spools& images, size_t boxes, size_t relationships, const fs::path& dir,
              const Json& categories, const std::vector<std::string>& attributes, size_t* num_val);

struct Labels {
  Json objects = Json::array(), relationships = Json::array();
};

}  // namespace

void ExportOptions::Check() const {
  ParseViews(views);
  ParseSplit(split);
  for (const std::string& f : formats) {
    if (f != "coco" && f != "json" && f != "sgg") {
      Fail("--format: unknown format '", f, "' (coco, sgg, json)");
    }
  }
  if (formats.empty()) Fail("--format: give at least one format (coco, sgg, json)");
  if (std::find(formats.begin(), formats.end(), "sgg") != formats.end()) {
    for (const auto& [name, share] : ParseSplit(split)) {
      if (name != "train" && name != "val" && name != "test") {
        Fail("--split: the sgg format knows train, val and test, not '", name, "'");
      }
    }
  }
  if (source != "automatic" && source != "ground_truth") {
    Fail("--source: expected automatic or ground_truth, got '", source, "'");
  }
  if (split_by != "room" && split_by != "building") {
    Fail("--split-by: expected room or building, got '", split_by, "'");
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) Fail("--quality: must be 1 to 100");
  if (!(min_visible_fraction >= 0 && min_visible_fraction <= 1)) {
    Fail("--min-visible-fraction: must be in [0, 1]");
  }
}

ExportResult Export(const std::vector<std::string>& databases, const std::string& out,
                    const ExportOptions& options) {
  options.Check();
  if (databases.empty()) Fail("export: give at least one database");
  const Views views = ParseViews(options.views);
  const auto splits = ParseSplit(options.split);
  const bool coco =
      std::find(options.formats.begin(), options.formats.end(), "coco") != options.formats.end();
  const bool sgg =
      std::find(options.formats.begin(), options.formats.end(), "sgg") != options.formats.end();
  const bool per_image =
      std::find(options.formats.begin(), options.formats.end(), "json") != options.formats.end();
  // What the folder was made with: a resumed export must use the same.
  const Json made_with = {{"views", options.views},
                          {"formats", options.formats},
                          {"source", options.source},
                          {"min_score", options.min_score},
                          {"accepted_only", options.accepted_only},
                          {"min_visible_pixels", options.min_visible_pixels},
                          {"min_visible_fraction", options.min_visible_fraction},
                          {"classes", options.classes},
                          {"split", options.split},
                          {"split_by", options.split_by},
                          {"seed", options.seed},
                          {"render", options.render},
                          {"databases", databases}};
  const fs::path made_with_path = fs::path(out) / "export.json";
  if (options.resume) {
    if (!per_image) Fail("--resume: needs the json format (its records are what it resumes from)");
    if (fs::exists(made_with_path)) {
      std::ifstream in(made_with_path);
      std::stringstream text;
      text << in.rdbuf();
      if (Json::parse(text.str(), nullptr, false) != made_with) {
        Fail(made_with_path.string(),
             ": the folder was exported with other options or "
             "databases; --resume needs the same");
      }
    }
  } else if (fs::exists(out) && !fs::is_empty(out) && !options.force) {
    Fail(out, ": not empty (give --force to write into it, or --resume to continue it)");
  }
  fs::create_directories(fs::path(out) / "images");
  if (coco) fs::create_directories(fs::path(out) / "coco");
  if (per_image) fs::create_directories(fs::path(out) / "json");
  if (sgg) fs::create_directories(fs::path(out) / "sgg" / "VG_100K");
  WriteWhole(made_with_path, made_with.dump(1) + "\n");
  const fs::path spool_dir = fs::path(out) / ".spool";
  fs::remove_all(spool_dir);
  fs::create_directories(spool_dir);
  struct RemoveWhenDone {  // the spools go, whether the export succeeds or fails
    fs::path dir;
    ~RemoveWhenDone() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } remove_spools{spool_dir};
  Spools sgg_images(spool_dir, "sgg"), coco_images(spool_dir, "images"),
      coco_annotations(spool_dir, "annotations");
  size_t sgg_boxes = 0, sgg_relationships = 0;
  auto add_sgg = [&](const std::string& split, const SggImage& image) {
    sgg_images[split].Add(image.ToJson());
    sgg_boxes += image.boxes.size();
    sgg_relationships += image.relationships.size();
  };
  const std::set<std::string> only(options.classes.begin(), options.classes.end());

  ExportResult result;
  Json categories = Json::array();
  std::vector<std::string> materials;  // the sgg attributes
  int64_t next_image = 1, next_annotation = 1;
  std::set<std::string> buildings_seen;
  for (const std::string& path : databases) {
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    if (materials.empty()) {
      db::Statement m = db->Prepare(sql::kExportMaterials);
      while (m.Step()) materials.push_back(m.Text(0));
    }
    if (categories.empty()) {
      db::Statement c = db->Prepare(sql::kExportCategories);
      while (c.Step()) {
        categories.push_back({{"id", c.Int(0)}, {"name", c.Text(1)}, {"supercategory", c.Text(2)}});
      }
    }
    db::Statement b = db->Prepare(sql::kExportBuilding);
    if (!b.Step()) Fail(path, ": no building (run ingest first)");
    std::string building = b.Text(0);
    if (!buildings_seen.insert(building).second) {
      building += "_" + std::to_string(buildings_seen.size());  // unique across the databases
      buildings_seen.insert(building);
    }
    std::map<int64_t, ObjectInfo> objects;
    {
      db::Statement s = db->Prepare(sql::kExportObjects);
      while (s.Step()) {
        ObjectInfo o{s.Text(1), s.Text(2),   s.Int(3),    s.Int(7),
                     s.Text(8), s.Double(4), s.OptInt(5), s.Text(6)};
        const bool source_ok = options.source == "ground_truth"
                                   ? o.source == "ground_truth"
                                   : (o.source == "automatic" || o.source == "manual");
        const bool review_ok = !options.accepted_only || s.Text(9) == "accepted";
        if (source_ok && review_ok && o.score >= options.min_score &&
            (only.empty() || only.count(o.cls))) {
          objects[s.Int(0)] = o;
        }
      }
    }
    if (objects.empty()) {
      Fail(path, ": no ", options.source,
           " objects to export (run the project stage, or choose "
           "--source)");
    }
    // An object's 1-based sgg label and attribute (its material; 0: none).
    auto label_of = [&](int64_t id) {
      const auto it = objects.find(id);
      return it == objects.end() ? 1 : static_cast<int>(it->second.class_index) + 1;
    };
    auto attribute_of = [&](int64_t id) {
      const auto it = objects.find(id);
      if (it == objects.end()) return 0;
      const auto m = std::find(materials.begin(), materials.end(), it->second.material);
      return m == materials.end() ? 0 : static_cast<int>(m - materials.begin()) + 1;
    };
    std::map<std::pair<int64_t, int64_t>, std::pair<bool, double>> pairs;  // same room, ratio
    {
      db::Statement s = db->Prepare(sql::kExportPairs);
      while (s.Step()) pairs[{s.Int(0), s.Int(1)}] = {!s.IsNull(2), s.OptDouble(3).value_or(1.0)};
    }
    std::map<int64_t, std::pair<std::optional<int64_t>, std::string>> camera_room;
    {
      db::Statement s = db->Prepare(sql::kExportCameraRooms);
      while (s.Step()) camera_room[s.Int(0)] = {s.OptInt(1), s.Text(2)};
    }
    query::SceneQuery q(*db);
    const std::vector<db::PanoramaRow> panoramas = db::ReadPanoramas(*db);
    size_t per_pano = views.panoramas ? 1 : 0;
    for (const Sample& s : views.samples) per_pano += s.n;
    for (const auto& [name, frames] : views.frame_sets) per_pano += frames.size();
    // Cameras of cameras:FILE belong to the nearest panorama (its room, its split); one at its
    // centre (within 5 cm) takes its pixels, one elsewhere has none of its own: rendered from
    // the mesh with --render, else refused.
    std::vector<int> camera_pano(views.cameras.size(), -1);
    std::vector<bool> rendered(views.cameras.size(), false);
    for (size_t i = 0; i < views.cameras.size(); ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (size_t k = 0; k < panoramas.size(); ++k) {
        const Pose& pp = panoramas[k].refined.value_or(panoramas[k].world_from_camera);
        const double d = (pp.position - views.cameras[i].world_from_camera.position).norm();
        if (d < best) best = d, camera_pano[i] = static_cast<int>(k);
      }
      rendered[i] = !(best <= 0.05);
      if (rendered[i] && !options.render) {
        Fail(views.cameras_file, ": [", i, "]: the camera is ", best,
             " m from the nearest panorama's centre, so it has no real pixels (give --render to "
             "render the mesh's colours)");
      }
    }
    std::unique_ptr<Mesh> mesh;
    std::unique_ptr<RaycastScene> scene;
    if (std::find(rendered.begin(), rendered.end(), true) != rendered.end()) {
      mesh = std::make_unique<Mesh>(db::ReadMesh(*db));
      scene = std::make_unique<RaycastScene>(*mesh);
    }
    Progress progress("export", "views", panoramas.size() * per_pano + views.cameras.size());

    for (size_t pano_index = 0; pano_index < panoramas.size(); ++pano_index) {
      const db::PanoramaRow& pano = panoramas[pano_index];
      const Pose pose = pano.refined.value_or(pano.world_from_camera);
      const auto& [room, room_category] = camera_room[pano.id];
      // The split: what the view's room (or building) hashes to, the same for all its views.
      Fnv1a64 h;
      const std::string key = options.split_by == "building"
                                  ? building
                                  : building + "/" + std::to_string(room.value_or(-pano.id));
      h.Update(&options.seed, sizeof options.seed);
      h.Update(key.data(), key.size());
      const double u = Random(h.Digest()).Uniform();  // FNV's high bits barely move: mix
      std::string split = splits.back().first;
      double acc = 0;
      for (const auto& [name, share] : splits) {
        acc += share;
        if (u < acc) {
          split = name;
          break;
        }
      }

      Image8 image;
      ReadPanoramaImage(pano, &image);
      struct View {
        std::string name;
        query::CameraSpec spec;
        Json view;
        std::optional<FrameSpec> frame;         // sampled by the frame sampler
        bool resample = false, render = false;  // a camera of cameras:FILE
      };
      std::vector<View> list;
      if (views.panoramas) {
        list.push_back({"pano", q.StoredCamera(pano.id), {{"kind", "panorama"}}, std::nullopt});
      }
      for (const auto& [set, frames] : views.frame_sets) {
        for (const FrameSpec& f : frames) {
          list.push_back({FileSafe(set) + "_" + FileSafe(f.Suffix()),
                          FrameCamera(pose, f),
                          {{"kind", "frame"},
                           {"set", set},
                           {"yaw", f.yaw_deg},
                           {"pitch", f.pitch_deg},
                           {"fov", f.fov_deg}},
                          f});
        }
      }
      for (size_t i = 0; i < views.cameras.size(); ++i) {
        if (camera_pano[i] != static_cast<int>(pano_index)) continue;
        View v{ViewName(i, "c"),
               views.cameras[i],
               {{"kind", "camera"}, {"index", i}, {"file", views.cameras_file}},
               std::nullopt};
        v.resample = !rendered[i];
        v.render = rendered[i];
        list.push_back(v);
      }
      for (const Sample& s : views.samples) {
        // Per panorama and spec, its own stream: adding panoramas does not move the others'.
        Random r(s.seed ^ std::hash<std::string>{}(building + "/" + pano.name));
        for (int k = 0; k < s.n; ++k) {
          FrameSpec f;
          f.yaw_deg = r.Uniform(-180, 180);
          f.pitch_deg = r.Uniform(s.pitch_lo, s.pitch_hi);
          f.fov_deg = r.Uniform(s.fov_lo, s.fov_hi);
          f.size = s.size;
          View v{
              ViewName(list.size()),
              FrameCamera(pose, f),
              {{"kind", "sample"}, {"yaw", f.yaw_deg}, {"pitch", f.pitch_deg}, {"fov", f.fov_deg}},
              f};
          if (s.height != s.size) {
            // Not square: the same horizontal field of view over W × H, resampled along each
            // pixel's ray (the frame sampler makes square frames).
            v.spec.height = s.height;
            v.spec.cy = 0.5 * s.height;
            v.frame.reset();
            v.resample = true;
          }
          list.push_back(v);
        }
      }
      // The sampled views' maps, prepared together once per panorama.
      std::unique_ptr<FrameSampler> sampler;
      {
        std::vector<FrameSpec> frames;
        for (const View& v : list) {
          if (v.frame) frames.push_back(*v.frame);
        }
        if (!frames.empty()) {
          sampler = std::make_unique<FrameSampler>(image.width, image.height);
          sampler->Prepare(frames);
          sampler->SetPanorama(image);
        }
      }
      for (View& v : list) {
        const std::string file = FileSafe(building) + "__" + FileSafe(pano.name) + "__" + v.name;
        const query::CameraSpec& spec = v.spec;
        // --resume: a view whose record and whole image an earlier run wrote is taken as is.
        if (options.resume) {
          const fs::path record = fs::path(out) / "json" / (file + ".json");
          const fs::path jpg = fs::path(out) / "images" / (file + ".jpg");
          Json j;
          if (fs::exists(record) && JpegComplete(jpg)) {
            std::ifstream in(record);
            j = Json::parse(in, nullptr, false);
          }
          if (j.is_object() && j.contains("image") && j.contains("objects") &&
              j.contains("relationships")) {
            const int64_t image_id = j["image"]["id"].get<int64_t>();
            next_image = std::max(next_image, image_id + 1);
            SggImage sgg_image;
            for (const Json& a : j["objects"]) {
              next_annotation = std::max(next_annotation, a["id"].get<int64_t>() + 1);
              if (coco) coco_annotations[split].Add(a);
              const int64_t id = a["object_id"].get<int64_t>();
              const auto& b = a["bbox"];
              sgg_image.AddBox(id,
                               {b[0].get<int>(), b[1].get<int>(), b[2].get<int>(), b[3].get<int>()},
                               label_of(id), attribute_of(id));
            }
            for (const Json& r : j["relationships"]) {
              const std::string p = r["predicate"];
              sgg_image.AddRelationship(r["subject"].get<int64_t>(), p, r["object"].get<int64_t>());
              ++result.per_predicate[p];
              ++result.relationships;
            }
            if (coco) coco_images[split].Add(j["image"]);
            if (sgg) {
              sgg_image.id = image_id;
              sgg_image.width = j["image"]["width"];
              sgg_image.height = j["image"]["height"];
              sgg_image.split = split;
              sgg_image.file = file + ".jpg";
              add_sgg(split, sgg_image);
            }
            result.objects += j["objects"].size();
            ++result.views;
            ++result.resumed;
            ++result.per_split[split];
            progress.Add();
            continue;
          }
        }
        // The image: the panorama itself, or the frame sampled from it.
        if (v.frame) {
          Image8 frame;
          sampler->SampleColor(*v.frame, &frame);
          WriteImageWhole(frame, fs::path(out) / "images" / (file + ".jpg"), options.jpeg_quality);
        } else if (v.resample || v.render) {
          Image8 frame;
          if (v.render) {
            RenderMesh(*mesh, *scene, spec, &frame);
          } else {
            ResampleFromPanorama(image, pose, spec, &frame);
          }
          WriteImageWhole(frame, fs::path(out) / "images" / (file + ".jpg"), options.jpeg_quality);
        } else {
          WriteImageWhole(image, fs::path(out) / "images" / (file + ".jpg"), options.jpeg_quality);
        }
        // Objects: the query layer's visibility and masks for this camera.
        const std::vector<query::VisibilityRow> visible = q.Visibility(spec);
        Labels labels;
        std::set<int64_t> kept;
        // The scene-graph loaders skip Visual Genome's four corrupt image ids: never use them.
        while (next_image == 1592 || next_image == 1722 || next_image == 4616 ||
               next_image == 4617) {
          ++next_image;
        }
        const int64_t image_id = next_image++;
        SggImage sgg_image;
        for (const query::VisibilityRow& row : visible) {
          const auto it = objects.find(row.object_id);
          if (it == objects.end() || row.visible_pixels < options.min_visible_pixels) continue;
          if (row.amodal_pixels <= 0 ||
              static_cast<double>(row.visible_pixels) / row.amodal_pixels <
                  options.min_visible_fraction) {
            continue;
          }
          const ObjectInfo& o = it->second;
          const Rle vis = q.Mask(spec, row.object_id, query::MaskKind::kVisible);
          const Rle amo = q.Mask(spec, row.object_id, query::MaskKind::kAmodal);
          int ax, ay, aw, ah;
          amo.BoundingBox(&ax, &ay, &aw, &ah);
          kept.insert(row.object_id);
          Json a = {
              {"id", next_annotation++},
              {"image_id", image_id},
              {"category_id", o.class_id},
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
              {"class", o.cls},
              {"score", o.score},
              {"room_id", o.room ? Json(*o.room) : Json()},
              {"room_category", o.room_category.empty() ? Json() : Json(o.room_category)}};
          labels.objects.push_back(a);
          sgg_image.AddBox(row.object_id, {row.bbox_x, row.bbox_y, row.bbox_w, row.bbox_h},
                           label_of(row.object_id), attribute_of(row.object_id));
          if (coco) coco_annotations[split].Add(a);
        }
        // Relationships between the view's objects.
        auto relate = [&](int64_t s, const std::string& p, int64_t o, Json extra = Json::object()) {
          Json r = {{"subject", s}, {"predicate", p}, {"object", o}};
          for (auto& [k, v] : extra.items()) r[k] = v;
          labels.relationships.push_back(r);
          sgg_image.AddRelationship(s, p, o);
          ++result.per_predicate[p];
          ++result.relationships;
        };
        for (const query::SpatialRow& r : q.SpatialOrder(spec)) {
          if (r.kind != "object" || !kept.count(r.a) || !kept.count(r.b)) continue;
          if (r.horizontal == "left") relate(r.a, "left of", r.b);
          if (r.horizontal == "right") relate(r.a, "right of", r.b);
          if (r.depth == "front") relate(r.a, "in front of", r.b);
          if (r.depth == "behind") relate(r.a, "behind", r.b);
          if (r.vertical == "above") relate(r.a, "above", r.b);
          if (r.vertical == "below") relate(r.a, "below", r.b);
        }
        for (const query::OcclusionRow& r : q.Occlusion(spec)) {
          if (kept.count(r.occluder) && kept.count(r.occludee)) {
            relate(r.occluder, "occludes", r.occludee, {{"fraction", r.fraction}});
          }
        }
        for (auto a = kept.begin(); a != kept.end(); ++a) {
          for (auto b = std::next(a); b != kept.end(); ++b) {
            const auto p = pairs.find({*a, *b});
            if (p == pairs.end()) continue;
            if (p->second.first) relate(*a, "in same room", *b);
            if (p->second.second > 1) relate(*a, "larger than", *b);
            if (p->second.second < 1) relate(*a, "smaller than", *b);
          }
        }
        Json camera = {{"projection", spec.panorama ? "equirectangular" : "pinhole"},
                       {"width", spec.width},
                       {"height", spec.height},
                       {"world_from_camera", PoseJson(spec.world_from_camera)}};
        if (!spec.panorama) {
          camera["intrinsics"] = {
              {"fx", spec.fx}, {"fy", spec.fy}, {"cx", spec.cx}, {"cy", spec.cy}};
        }
        Json img = {{"id", image_id},
                    {"file_name", file + ".jpg"},
                    {"width", spec.width},
                    {"height", spec.height},
                    {"building", building},
                    {"panorama", pano.name},
                    {"view", v.view},
                    {"camera", camera},
                    {"room_id", room ? Json(*room) : Json()},
                    {"room_category", room_category.empty() ? Json() : Json(room_category)},
                    {"split", split},
                    {"rendered", v.render}};
        if (coco) coco_images[split].Add(img);
        if (per_image) {
          Json j = {
              {"image", img}, {"objects", labels.objects}, {"relationships", labels.relationships}};
          WriteWhole(fs::path(out) / "json" / (file + ".json"), j.dump(1) + "\n");
        }
        result.objects += labels.objects.size();
        if (sgg) {
          sgg_image.id = image_id;
          sgg_image.width = spec.width;
          sgg_image.height = spec.height;
          sgg_image.split = split;
          sgg_image.file = file + ".jpg";
          add_sgg(split, sgg_image);
        }
        ++result.views;
        ++result.per_split[split];
        progress.Add();
      }
    }
  }
  if (sgg) {
    WriteSgg(sgg_images, sgg_boxes, sgg_relationships, fs::path(out), categories, materials,
             &result.sgg_num_val);
  }
  if (coco) {
    // Streamed from the spools: {"info", "licenses", "images", "annotations", "categories",
    // "predicates"}, the keys in that order.
    const Json info = {{"description", "sg3d export"}, {"version", "1.0"}};
    for (const auto& [name, share] : splits) {
      const fs::path path = fs::path(out) / "coco" / ("instances_" + name + ".json");
      WriteFileWhole(path.string(), [&](std::ostream& o) {
        o << "{\"info\":" << info.dump() << ",\"licenses\":[],\"images\":[";
        coco_images[name].CopyAsArray(o);
        o << "],\"annotations\":[";
        coco_annotations[name].CopyAsArray(o);
        o << "],\"categories\":" << categories.dump()
          << ",\"predicates\":" << Json(ExportPredicates()).dump() << "}\n";
      });
    }
  }
  return result;
}

namespace {

// One int32 dataset of `rows` × `cols` (a vector when cols is 0) of an HDF5 file, written
// front to back a block of rows at a time.
class Column {
 public:
  Column(hid_t file, const char* name, size_t rows, size_t cols, std::string path)
      : name_(name), cols_(cols), path_(std::move(path)) {
    hsize_t dims[2] = {rows, cols};
    const hid_t space = H5Screate_simple(cols ? 2 : 1, dims, nullptr);
    set_ = H5Dcreate2(file, name, H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Sclose(space);
    if (set_ < 0) Fail(path_, ": cannot create the dataset '", name_, "'");
  }
  Column(const Column&) = delete;
  ~Column() { H5Dclose(set_); }
  void Add(int32_t value) {
    buffer_.push_back(value);
    if (buffer_.size() >= (1u << 16) && buffer_.size() % std::max<size_t>(cols_, 1) == 0) Flush();
  }
  void Flush() {
    const size_t width = std::max<size_t>(cols_, 1), rows = buffer_.size() / width;
    if (rows == 0) return;
    hsize_t start[2] = {written_, 0}, count[2] = {rows, cols_};
    const hid_t file_space = H5Dget_space(set_);
    const hid_t memory_space = H5Screate_simple(cols_ ? 2 : 1, count, nullptr);
    herr_t rc = H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    if (rc >= 0) {
      rc = H5Dwrite(set_, H5T_NATIVE_INT32, memory_space, file_space, H5P_DEFAULT, buffer_.data());
    }
    H5Sclose(memory_space);
    H5Sclose(file_space);
    if (rc < 0) Fail(path_, ": cannot write the dataset '", name_, "' (disk full?)");
    written_ += rows;
    buffer_.clear();
  }

 private:
  hid_t set_ = -1;
  std::string name_;
  size_t cols_;
  std::string path_;
  std::vector<int32_t> buffer_;
  hsize_t written_ = 0;
};

}  // namespace

namespace {

void WriteSgg(Spools& spools, size_t boxes, size_t nrel, const fs::path& dir,
              const Json& categories, const std::vector<std::string>& attributes, size_t* num_val) {
  // The loaders take val as the first num_val_im images flagged train (0); test is flag 2.
  const std::vector<std::string> order = {"val", "train", "test"};
  auto for_each_image = [&](auto&& f) {
    for (const std::string& split : order) {
      if (spools.has(split))
        spools[split].ForEach([&](const Json& j) { f(SggImage::FromJson(j)); });
    }
  };
  size_t n = 0;
  for (const std::string& split : order) n += spools.has(split) ? spools[split].size() : 0;
  *num_val = spools.has("val") ? spools["val"].size() : 0;
  std::map<std::string, size_t> object_count, predicate_count, attribute_count;
  const fs::path h5 = dir / "sgg" / "VG-SGG-with-attri.h5";
  const std::string tmp = h5.string() + ".part";
  const fs::path image_data = dir / "sgg" / "image_data.json";
  const hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) Fail(tmp, ": cannot create the HDF5 file");
  try {
    Column split(file, "split", n, 0, tmp), first_box(file, "img_to_first_box", n, 0, tmp),
        last_box(file, "img_to_last_box", n, 0, tmp),
        first_rel(file, "img_to_first_rel", n, 0, tmp),
        last_rel(file, "img_to_last_rel", n, 0, tmp), labels(file, "labels", boxes, 1, tmp),
        attrs(file, "attributes", boxes, 10, tmp), b1024(file, "boxes_1024", boxes, 4, tmp),
        b512(file, "boxes_512", boxes, 4, tmp), rels(file, "relationships", nrel, 2, tmp),
        predicates(file, "predicates", nrel, 1, tmp);
    int32_t base = 0, rel_base = 0;
    WriteFileWhole(image_data.string(), [&](std::ostream& data) {
      data << '[';
      bool first = true;
      for_each_image([&](const SggImage& im) {
        split.Add(im.split == "test" ? 2 : 0);
        const auto nb = static_cast<int32_t>(im.boxes.size());
        first_box.Add(nb ? base : -1);
        last_box.Add(nb ? base + nb - 1 : -1);
        const double side = std::max(im.width, im.height);
        for (size_t k = 0; k < im.boxes.size(); ++k) {
          const auto& [x, y, w, h] = im.boxes[k];
          labels.Add(im.labels[k]);
          ++object_count[categories[im.labels[k] - 1]["name"].get<std::string>()];
          attrs.Add(im.attributes[k]);
          for (int a = 1; a < 10; ++a) attrs.Add(0);
          if (im.attributes[k] > 0) ++attribute_count[attributes[im.attributes[k] - 1]];
          // Centre x, y, width, height at the scale where the longer side is 1024 (512): the
          // loaders undo it with box / 1024 * max(w, h) and need w, h > 0.
          for (const auto& [scale, column] :
               {std::pair<double, Column*>{1024, &b1024}, std::pair<double, Column*>{512, &b512}}) {
            const double f = scale / side;
            column->Add(static_cast<int32_t>(std::lround((x + 0.5 * w) * f)));
            column->Add(static_cast<int32_t>(std::lround((y + 0.5 * h) * f)));
            column->Add(std::max<int32_t>(1, static_cast<int32_t>(std::lround(w * f))));
            column->Add(std::max<int32_t>(1, static_cast<int32_t>(std::lround(h * f))));
          }
        }
        const auto nr = static_cast<int32_t>(im.relationships.size());
        first_rel.Add(nr ? rel_base : -1);
        last_rel.Add(nr ? rel_base + nr - 1 : -1);
        for (const auto& [s, o, p] : im.relationships) {
          rels.Add(base + s);
          rels.Add(base + o);
          predicates.Add(p);
          ++predicate_count[ExportPredicates()[p - 1]];
        }
        base += nb, rel_base += nr;
        data << (first ? "" : ",")
             << Json({{"width", im.width},
                      {"height", im.height},
                      {"image_id", im.id},
                      {"url", im.file},
                      {"coco_id", nullptr},
                      {"flickr_id", nullptr}})
                    .dump();
        first = false;
        // The loaders open VG_100K/<image_id>.jpg: a link to the exported image.
        const fs::path link = dir / "sgg" / "VG_100K" / (std::to_string(im.id) + ".jpg");
        std::error_code ec;
        fs::remove(link, ec);
        fs::create_hard_link(dir / "images" / im.file, link, ec);
        if (ec) fs::copy_file(dir / "images" / im.file, link);
      });
      data << "]\n";
    });
    for (Column* c : {&split, &first_box, &last_box, &first_rel, &last_rel, &labels, &attrs, &b1024,
                      &b512, &rels, &predicates}) {
      c->Flush();
    }
  } catch (...) {
    H5Fclose(file);
    fs::remove(tmp);
    throw;
  }
  if (H5Fclose(file) < 0) Fail(tmp, ": cannot close the HDF5 file (disk full?)");
  fs::rename(tmp, h5);

  Json dicts = {{"label_to_idx", Json::object()},     {"idx_to_label", Json::object()},
                {"predicate_to_idx", Json::object()}, {"idx_to_predicate", Json::object()},
                {"attribute_to_idx", Json::object()}, {"idx_to_attribute", Json::object()}};
  for (size_t k = 0; k < categories.size(); ++k) {
    const std::string name = categories[k]["name"];
    dicts["label_to_idx"][name] = k + 1;
    dicts["idx_to_label"][std::to_string(k + 1)] = name;
  }
  for (size_t k = 0; k < ExportPredicates().size(); ++k) {
    dicts["predicate_to_idx"][ExportPredicates()[k]] = k + 1;
    dicts["idx_to_predicate"][std::to_string(k + 1)] = ExportPredicates()[k];
  }
  for (size_t k = 0; k < attributes.size(); ++k) {
    dicts["attribute_to_idx"][attributes[k]] = k + 1;
    dicts["idx_to_attribute"][std::to_string(k + 1)] = attributes[k];
  }
  dicts["object_count"] = object_count;
  dicts["predicate_count"] = predicate_count;
  dicts["attribute_count"] = attribute_count;
  WriteWhole(dir / "sgg" / "VG-SGG-dicts-with-attri.json", dicts.dump() + "\n");
}

}  // namespace

}  // namespace sg3d
