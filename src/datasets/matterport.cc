// Matterport3D houses (docs/DATASETS.md, "Matterport3D"): SRC/<house>/ with
//   house_segmentations/<house>.ply     the mesh, z up, with face_material (segment id),
//                                       face_segment (object index) and face_category per face
//   house_segmentations/<house>.house   levels, regions (rooms), panoramas, categories,
//                                       objects, segments (ASCII 1.1, read as mpview does)
//   undistorted_camera_parameters/<house>.conf   camera → world of every image
//   matterport_skybox_images/<pano>_skybox<k>_sami.jpg   six cube faces per panorama
// The skyboxes are stitched into equirectangular panoramas in the work folder.
#include <sys/stat.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "scan/image_header.h"
#include "scan/mesh_io.h"
#include "util/error.h"
#include "util/limits.h"
#include "util/progress.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

// OpenCV axes from the Matterport camera's (x right, y up, looking along −z).
const Eigen::Matrix3d& Flip() {
  static const Eigen::Matrix3d f = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return f;
}

// The skyboxes' orientations relative to skybox 1, in the Matterport camera's axes (the
// Matterport3D Simulator's depth_to_skybox.py: "skybox index 1 is the same orientation as
// camera image 1_5").
const Eigen::Matrix3d& SkyboxTransform(int k) {
  static const Eigen::Matrix3d t[6] = {
      (Eigen::Matrix3d() << 1, 0, 0, 0, 0, -1, 0, 1, 0).finished(),   // up
      Eigen::Matrix3d::Identity(),                                    // i1_5
      (Eigen::Matrix3d() << 0, 0, -1, 0, 1, 0, 1, 0, 0).finished(),   // right
      (Eigen::Matrix3d() << -1, 0, 0, 0, 1, 0, 0, 0, -1).finished(),  // behind
      (Eigen::Matrix3d() << 0, 0, 1, 0, 1, 0, -1, 0, 0).finished(),   // left
      (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished()};  // down
  return t[k];
}

// Whitespace-separated tokens of a .house file, read in the order mpview's ReadAsciiFile reads
// them; errors name the file, the record and what was expected.
class Tokens {
 public:
  explicit Tokens(const std::string& path) : path_(path), in_(path) {
    if (!in_) Fail(path, ": cannot open");
  }
  std::string Word(const std::string& what) {
    std::string w;
    if (!(in_ >> w)) Fail(path_, ": ", where_, ": ended before ", what);
    return w;
  }
  void Expect(const std::string& cmd) {
    const std::string w = Word("'" + cmd + "'");
    if (w != cmd) Fail(path_, ": ", where_, ": expected '", cmd, "', got '", w, "'");
  }
  double Number(const std::string& what) {
    const std::string w = Word(what);
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end != w.c_str() + w.size() || !std::isfinite(v)) {
      Fail(path_, ": ", where_, ": ", what, " '", w, "' is not a finite number");
    }
    return v;
  }
  long Int(const std::string& what) {
    const std::string w = Word(what);
    char* end = nullptr;
    const long v = std::strtol(w.c_str(), &end, 10);
    if (end != w.c_str() + w.size()) {
      Fail(path_, ": ", where_, ": ", what, " '", w, "' is not an integer");
    }
    return v;
  }
  Eigen::Vector3d Point(const std::string& what) {
    const double x = Number(what), y = Number(what), z = Number(what);
    return {x, y, z};
  }
  void Skip(int n, const std::string& what) {
    for (int i = 0; i < n; ++i) Word(what);
  }
  void At(const std::string& where) { where_ = where; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ifstream in_;
  std::string where_ = "header";
};

struct House {
  struct Region {
    int level = -1;
    std::string label;
  };
  struct Panorama {
    std::string name;
    int region = -1;
    Eigen::Vector3d position;
  };
  struct Category {
    std::string raw, mpcat40;
  };
  struct Object {
    int region = -1, category = -1;
  };
  std::string name;
  int levels = 0;
  std::vector<Region> regions;
  std::vector<Panorama> panoramas;
  std::vector<Category> categories;
  std::vector<Object> objects;
  std::map<long, int> segment_object;  // segment id (face_material) → object index, −1 none
};

std::string Unhash(std::string s) {  // labels write spaces as '#'
  for (char& c : s) {
    if (c == '#') c = ' ';
  }
  return s == "-" ? "" : s;
}

House ReadHouse(const std::string& path) {
  Tokens t(path);
  House h;
  const std::string ascii = t.Word("'ASCII'"), version = t.Word("the version");
  if (ascii != "ASCII")
    Fail(path, ": expected a .house file starting 'ASCII 1.1', got '", ascii, "'");
  if (version != "1.1") Fail(path, ": .house version '", version, "', expected 1.1");
  t.Expect("H");
  h.name = t.Word("the house name");
  t.Word("the house label");
  const long nimages = t.Int("#images"), npanoramas = t.Int("#panoramas"),
             nvertices = t.Int("#vertices"), nsurfaces = t.Int("#surfaces"),
             nsegments = t.Int("#segments"), nobjects = t.Int("#objects"),
             ncategories = t.Int("#categories"), nregions = t.Int("#regions"),
             nportals = t.Int("#portals"), nlevels = t.Int("#levels");
  for (long n : {nimages, npanoramas, nvertices, nsurfaces, nsegments, nobjects, ncategories,
                 nregions, nportals, nlevels}) {
    if (n < 0 || n > 50'000'000) Fail(path, ": header: a count of ", n, " is out of range");
  }
  t.Skip(5 + 6 + 5, "the header's box");
  auto at = [&](const char* what, long i) { t.At(std::string(what) + " " + std::to_string(i)); };
  // Records sg3d does not use: their kind checked, their fields (after the kind) skipped.
  auto skip = [&](long count, const char* what, const char* cmd, int fields) {
    for (long i = 0; i < count; ++i) {
      at(what, i);
      t.Expect(cmd);
      t.Skip(fields, std::string("the ") + what + "'s fields");
    }
  };
  skip(nlevels, "level", "L", 17);
  h.levels = static_cast<int>(nlevels);
  for (long i = 0; i < nregions; ++i) {
    at("region", i);
    t.Expect("R");
    t.Int("region_index");
    House::Region r;
    r.level = static_cast<int>(t.Int("level_index"));
    t.Skip(2, "two zeros");
    r.label = t.Word("the region label");
    t.Skip(3 + 6 + 1 + 4, "the region's position, box and height");
    if (r.level >= nlevels) Fail(path, ": region ", i, ": level_index ", r.level, " of ", nlevels);
    h.regions.push_back(r);
  }
  skip(nportals, "portal", "P", 14);
  skip(nsurfaces, "surface", "S", 21);
  skip(nvertices, "vertex", "V", 12);
  for (long i = 0; i < npanoramas; ++i) {
    at("panorama", i);
    t.Expect("P");
    House::Panorama p;
    p.name = t.Word("the panorama name");
    // Names become the stitched panoramas' file names: checked before any path is made.
    if (const std::string_view problem = limits::NameProblem(p.name); !problem.empty()) {
      Fail(path, ": panorama ", i, ": the name '", p.name, "' ", problem);
    }
    t.Int("panorama_index");
    p.region = static_cast<int>(t.Int("region_index"));
    t.Skip(1, "a zero");
    p.position = t.Point("the panorama position");
    t.Skip(5, "five zeros");
    h.panoramas.push_back(p);
  }
  skip(nimages, "image", "I", 40);
  for (long i = 0; i < ncategories; ++i) {
    at("category", i);
    t.Expect("C");
    t.Int("category_index");
    t.Int("label_id");
    House::Category c;
    c.raw = Unhash(t.Word("label_name"));
    t.Int("mpcat40_id");
    c.mpcat40 = Unhash(t.Word("mpcat40_name"));
    t.Skip(5, "five zeros");
    h.categories.push_back(c);
  }
  for (long i = 0; i < nobjects; ++i) {
    at("object", i);
    t.Expect("O");
    t.Int("object_index");
    House::Object o;
    o.region = static_cast<int>(t.Int("region_index"));
    o.category = static_cast<int>(t.Int("category_index"));
    t.Skip(12 + 8, "the object's box");
    if (o.region >= nregions)
      Fail(path, ": object ", i, ": region_index ", o.region, " of ", nregions);
    if (o.category >= ncategories) {
      Fail(path, ": object ", i, ": category_index ", o.category, " of ", ncategories);
    }
    h.objects.push_back(o);
  }
  for (long i = 0; i < nsegments; ++i) {
    at("segment", i);
    t.Expect("E");
    t.Int("segment_index");
    const long object = t.Int("object_index");
    const long id = t.Int("id");
    t.Skip(1 + 3 + 6 + 5, "the segment's area, position and box");
    if (object >= nobjects)
      Fail(path, ": segment ", i, ": object_index ", object, " of ", nobjects);
    h.segment_object[id] = static_cast<int>(object);
  }
  for (const House::Panorama& p : h.panoramas) {
    if (p.region >= nregions) Fail(path, ": panorama ", p.name, ": region_index out of range");
  }
  return h;
}

// Camera → world of every image of the .conf, by colour image stem (<pano>_i<c>_<y>).
std::map<std::string, Eigen::Matrix4d> ReadConf(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail(path, ": not found (the cameras' poses: undistorted_camera_parameters/)");
  std::map<std::string, Eigen::Matrix4d> out;
  std::string line;
  for (size_t number = 1; std::getline(in, line); ++number) {
    std::istringstream ls(line);
    std::string cmd, depth, color;
    if (!(ls >> cmd) || cmd != "scan") continue;
    if (!(ls >> depth >> color))
      Fail(path, ":", number, ": expected 'scan DEPTH COLOR m00 ... m33'");
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) {
      double v = 0;
      if (!(ls >> v) || !std::isfinite(v)) {
        Fail(path, ":", number, ": expected 16 numbers of the camera → world matrix");
      }
      m(k / 4, k % 4) = v;
    }
    const size_t dot = color.rfind('.');
    out[color.substr(0, dot)] = m;
  }
  return out;
}

// Where each panorama pixel samples the six faces laid side by side (the face its ray leaves
// the cube through, clamped inside it): the same for every panorama of one face size.
struct StitchMaps {
  int face = 0, width = 0, height = 0;
  cv::Mat map_x, map_y;
};

StitchMaps MakeStitchMaps(int s) {
  StitchMaps m;
  m.face = s;
  m.width = std::min(4 * s, 4096);
  m.height = m.width / 2;
  const EquirectangularModel model(m.width, m.height);
  Eigen::Matrix3d a[6];
  for (int k = 0; k < 6; ++k) a[k] = MatterportSkyboxFromPanorama(k);
  m.map_x.create(m.height, m.width, CV_32F);
  m.map_y.create(m.height, m.width, CV_32F);
  const double half = 0.5 * s;
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      const Eigen::Vector3d d = model.PixelToRay(x + 0.5, y + 0.5);
      int best = 0;
      Eigen::Vector3d dk = a[0] * d;
      for (int k = 1; k < 6; ++k) {
        const Eigen::Vector3d c = a[k] * d;
        if (c.z() > dk.z()) {
          best = k;
          dk = c;
        }
      }
      const double u = std::clamp(half + half * dk.x() / dk.z(), 0.5, s - 0.5);
      const double v = std::clamp(half + half * dk.y() / dk.z(), 0.5, s - 0.5);
      m.map_x.at<float>(y, x) = static_cast<float>(best * s + u - 0.5);
      m.map_y.at<float>(y, x) = static_cast<float>(v - 0.5);
    }
  }
  return m;
}

// The six faces, stitched into an equirectangular panorama (pose as MatterportPanoramaPose),
// bilinearly. `maps` is made for the faces' size on first use.
void Stitch(const std::vector<fs::path>& faces, const fs::path& out, std::mutex* maps_mutex,
            std::map<int, StitchMaps>* maps) {
  std::vector<cv::Mat> images;
  for (const fs::path& f : faces) {
    cv::Mat m = cv::imread(f.string(), cv::IMREAD_COLOR);
    if (m.empty()) Fail(f.string(), ": cannot read skybox image");
    if (m.cols != m.rows || (!images.empty() && m.size() != images[0].size())) {
      Fail(f.string(), ": skybox image is ", m.cols, "x", m.rows,
           ", expected a square the size of the other faces");
    }
    images.push_back(m);
  }
  const int s = images[0].cols;
  cv::Mat atlas;
  cv::hconcat(images, atlas);
  const StitchMaps* m = nullptr;
  {
    std::lock_guard<std::mutex> lock(*maps_mutex);
    auto it = maps->find(s);
    if (it == maps->end()) it = maps->emplace(s, MakeStitchMaps(s)).first;
    m = &it->second;  // std::map nodes stay put
  }
  cv::Mat pano;
  cv::remap(atlas, pano, m->map_x, m->map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  fs::create_directories(out.parent_path());
  const fs::path tmp = out.string() + ".tmp.jpg";
  if (!cv::imwrite(tmp.string(), pano, {cv::IMWRITE_JPEG_QUALITY, 95})) {
    Fail(tmp.string(), ": cannot write the stitched panorama");
  }
  fs::rename(tmp, out);
}

}  // namespace

Eigen::Matrix3d MatterportSkyboxFromPanorama(int k) {
  return Flip() * SkyboxTransform(k).transpose() * Flip();
}

Pose MatterportPanoramaPose(const Eigen::Matrix3d& i1_5_to_world, const Eigen::Vector3d& centre) {
  Pose p;
  p.position = centre;
  p.rotation = Eigen::Quaterniond(i1_5_to_world * Flip()).normalized();
  return p;
}

Eigen::Matrix3d MatterportI15ToWorld(const Pose& panorama) {
  return panorama.rotation.toRotationMatrix() * Flip();
}

const NameTable& MatterportRegionTable() {
  static const NameTable table = {
      {"a", "bathroom"},      {"b", "bedroom"},      {"c", "closet"},
      {"d", "dining_room"},   {"e", "lobby"},        {"f", "living_room"},
      {"g", "garage"},        {"h", "corridor"},     {"j", "utility_room"},
      {"k", "kitchen"},       {"l", "living_room"},  {"n", "living_room"},
      {"o", "home_office"},   {"r", "playroom"},     {"s", "staircase"},
      {"t", "bathroom"},      {"u", "utility_room"}, {"v", "television_room"},
      {"w", "exercise_room"}, {"D", "dining_room"}};
  return table;
}

const NameTable& MatterportRawLabelTable() {
  static const NameTable table = {{"chair", "chair"},
                                  {"office chair", "chair"},
                                  {"dining chair", "chair"},
                                  {"sofa", "couch"},
                                  {"couch", "couch"},
                                  {"bed", "bed"},
                                  {"toilet", "toilet"},
                                  {"tv", "tv"},
                                  {"television", "tv"},
                                  {"sink", "sink"},
                                  {"plant", "potted plant"},
                                  {"potted plant", "potted plant"},
                                  {"refrigerator", "refrigerator"},
                                  {"fridge", "refrigerator"},
                                  {"microwave", "microwave"},
                                  {"oven", "oven"},
                                  {"toaster", "toaster"},
                                  {"laptop", "laptop"},
                                  {"keyboard", "keyboard"},
                                  {"book", "book"},
                                  {"books", "book"},
                                  {"bottle", "bottle"},
                                  {"vase", "vase"},
                                  {"clock", "clock"},
                                  {"bowl", "bowl"},
                                  {"cup", "cup"},
                                  {"umbrella", "umbrella"},
                                  {"suitcase", "suitcase"},
                                  {"backpack", "backpack"},
                                  {"teddy bear", "teddy bear"},
                                  {"dining table", "dining table"},
                                  {"kitchen table", "dining table"},
                                  {"table", "dining table"},
                                  {"bench", "bench"}};
  return table;
}

const NameTable& MatterportMpcat40Table() {
  static const NameTable table = {{"chair", "chair"},        {"table", "dining table"},
                                  {"sofa", "couch"},         {"bed", "bed"},
                                  {"plant", "potted plant"}, {"sink", "sink"},
                                  {"toilet", "toilet"},      {"tv_monitor", "tv"}};
  return table;
}

std::string MatterportRegionCategory(const std::string& label) {
  return LookupName(MatterportRegionTable(), label);
}

std::string MatterportCocoClass(const std::string& raw_label, const std::string& mpcat40) {
  std::string raw = raw_label;
  for (char& c : raw) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::string by_raw = LookupName(MatterportRawLabelTable(), raw);
  return by_raw.empty() ? LookupName(MatterportMpcat40Table(), mpcat40) : by_raw;
}

Scan ReadMatterport(const std::string& src, const SourceOptions& options) {
  if (!fs::is_directory(src)) Fail(src, ": not a Matterport3D house folder (no such directory)");
  std::string house_id = fs::path(src).lexically_normal().filename().string();
  if (house_id.empty()) house_id = fs::path(src).lexically_normal().parent_path().filename();
  const fs::path dir(src);
  Scan scan;
  scan.dir = src;
  scan.name = house_id;
  scan.mesh_file = "house_segmentations/" + house_id + ".ply";
  scan.mesh_path = (dir / scan.mesh_file).string();
  scan.json_path = (dir / "house_segmentations" / (house_id + ".house")).string();
  for (const std::string& p : {scan.mesh_path, scan.json_path}) {
    if (!fs::exists(p)) {
      Fail(p,
           ": not found (a Matterport3D house folder holds house_segmentations/<house>.ply and "
           ".house, undistorted_camera_parameters/<house>.conf and matterport_skybox_images/)");
    }
  }
  const House house = ReadHouse(scan.json_path);
  const std::map<std::string, Eigen::Matrix4d> conf =
      ReadConf((dir / "undistorted_camera_parameters" / (house_id + ".conf")).string());

  SG3D_CHECK(!options.work_dir.empty(), "the Matterport reader needs a work folder");
  const fs::path work = fs::path(options.work_dir) / "matterport" / house_id;
  // First the panoramas to stitch (in parallel: each is independent), then the cameras in the
  // .house's order.
  struct Todo {
    std::vector<fs::path> faces;
    fs::path out;
  };
  std::vector<Todo> todo;
  std::vector<ScanCamera> cameras;
  size_t skipped = 0;
  for (const House::Panorama& p : house.panoramas) {
    std::vector<fs::path> faces;
    for (int k = 0; k < 6; ++k) {
      faces.push_back(dir / "matterport_skybox_images" /
                      (p.name + "_skybox" + std::to_string(k) + "_sami.jpg"));
    }
    const auto i15 = conf.find(p.name + "_i1_5");
    bool complete = i15 != conf.end();
    for (const fs::path& f : faces) complete = complete && FileExists(f.string());
    if (!complete) {
      if (++skipped <= 5) {
        scan.notes.push_back("panorama " + p.name + ": no six skybox images or no image i1_5 in " +
                             house_id + ".conf; skipped");
      }
      continue;
    }
    // Its centre: the mean of its images' centres (the tripod's axis), else the .house's.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& [stem, m] : conf) {
      if (stem.rfind(p.name + "_i", 0) == 0) {
        centre += m.block<3, 1>(0, 3);
        ++n;
      }
    }
    centre = n ? Eigen::Vector3d(centre / n) : p.position;
    const Eigen::Matrix3d r = i15->second.block<3, 3>(0, 0);
    if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
        r.determinant() < 0) {
      Fail(house_id, ".conf: image ", p.name, "_i1_5: its camera → world matrix is not a rotation");
    }
    ScanCamera cam;
    cam.name = p.name;
    const fs::path out = work / (p.name + ".jpg");
    if (!NewerThanAll(out.string(), {faces.begin(), faces.end()})) todo.push_back({faces, out});
    cam.path = out.string();
    cam.file = cam.path;
    cam.world_from_camera = MatterportPanoramaPose(r, centre);
    cameras.push_back(std::move(cam));
  }
  {
    Progress progress("ingest", "panoramas stitched", todo.size());
    std::mutex maps_mutex;
    std::map<int, StitchMaps> maps;
    std::vector<std::string> errors(todo.size());
    tbb::parallel_for(size_t{0}, todo.size(), [&](size_t i) {
      try {
        Stitch(todo[i].faces, todo[i].out, &maps_mutex, &maps);
      } catch (const Error& e) {
        errors[i] = e.what();
      }
      progress.Add();
    });
    for (const std::string& e : errors) {
      if (!e.empty()) Fail(e);
    }
  }
  for (ScanCamera& cam : cameras) {
    const ImageHeader h = ReadImageHeader(cam.path);
    cam.width = h.width;
    cam.height = h.height;
    CheckCamera(cam, scan.json_path + ": panorama " + cam.name);
    scan.panoramas.push_back(std::move(cam));
  }
  if (skipped > 5) scan.notes.push_back(std::to_string(skipped) + " panoramas skipped");
  if (scan.panoramas.empty()) Fail(scan.json_path, ": no panorama with its six skybox images");

  // The annotation, per face: face_material is the segment, the segment's object gives the
  // class and the region (room), as mpview reads the house.
  const Mesh mesh = ReadMesh(scan.mesh_path);
  const auto material = mesh.face_properties.find("face_material");
  if (material == mesh.face_properties.end()) {
    Fail(scan.mesh_path, ": no face property face_material (the house segmentation's segment ids)");
  }
  const fs::path ann = fs::path(options.work_dir) / "matterport_annotation";
  fs::create_directories(ann);
  std::ofstream objects(ann / "objects.txt"), rooms(ann / "rooms.txt");
  std::vector<std::string> object_line(house.objects.size()), room_line(house.regions.size());
  for (size_t r = 0; r < house.regions.size(); ++r) {
    const std::string& label = house.regions[r].label;
    const std::string category = MatterportRegionCategory(label);
    // Junk ('Z': mirror reflections, floating points) is not a room.
    room_line[r] = label == "Z" ? "-\n"
                                : "region_" + std::to_string(r) +
                                      (category.empty() ? "" : "\t" + category) + "\n";
  }
  for (size_t o = 0; o < house.objects.size(); ++o) {
    const House::Object& ob = house.objects[o];
    const std::string coco = ob.category < 0
                                 ? ""
                                 : MatterportCocoClass(house.categories[ob.category].raw,
                                                       house.categories[ob.category].mpcat40);
    object_line[o] = coco.empty() ? "-\n" : "object_" + std::to_string(o) + "\t" + coco + "\n";
  }
  for (double m : material->second) {
    const auto seg = house.segment_object.find(static_cast<long>(m));
    const int o = seg == house.segment_object.end() ? -1 : seg->second;
    objects << (o < 0 ? "-\n" : object_line[o]);
    const int r = o < 0 ? -1 : house.objects[o].region;
    rooms << (r < 0 ? "-\n" : room_line[r]);
  }
  if (!objects || !rooms) Fail(ann.string(), ": cannot write the annotation's label files");
  scan.truth_objects_file = (ann / "objects.txt").string();
  scan.truth_rooms_file = (ann / "rooms.txt").string();
  return scan;
}

}  // namespace sg3d
