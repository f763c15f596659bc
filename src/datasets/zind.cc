// ZInD homes (docs/DATASETS.md, "ZInD"): SRC/<home>/zind_data.json and panos/*.jpg. ZInD has
// no mesh: the reader builds one from the room layouts (floors, ceilings, walls with their
// door, window and opening holes) into the work folder, poses the panoramas by the layouts'
// placements, and takes the rooms and their labels as ground truth.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "scan/image_header.h"
#include "scan/mesh_io.h"
#include "util/error.h"
#include "util/limits.h"
#include "util/json_fields.h"

namespace sg3d {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

constexpr double kSlab = 0.3;      // m between a storey's highest ceiling and the next floor
constexpr double kMaxEdge = 0.25;  // m, tessellation of the built mesh

const Eigen::Matrix3d& Mirror() {  // ZInD's plan frame is left-handed: flip y
  static const Eigen::Matrix3d m = Eigen::Vector3d(1, -1, 1).asDiagonal();
  return m;
}

Eigen::Matrix3d Rot3(double degrees) {
  return Eigen::AngleAxisd(degrees * M_PI / 180.0, Eigen::Vector3d::UnitZ()).matrix();
}

// sg3d's camera axes (x right, y down, z forward) in a panorama's local layout frame: the
// centre column looks along local +y, local −x is to the right (the official
// cartesian_to_sphere takes the azimuth atan2(−x, y)), z up.
const Eigen::Matrix3d& LocalFromCamera() {
  static const Eigen::Matrix3d q = (Eigen::Matrix3d() << -1, 0, 0, 0, 0, 1, 0, -1, 0).finished();
  return q;
}

const Json& Field(const Json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) Fail(where, ": ", key, ": required field is missing");
  return j[key];
}
double Number(const Json& j, const char* key, const std::string& where) {
  const Json& v = Field(j, key, where);
  if (!v.is_number() || !std::isfinite(v.get<double>())) {
    Fail(where, ": ", key, ": expected a finite number");
  }
  return v.get<double>();
}
std::vector<Eigen::Vector2d> Points(const Json& list, const std::string& where) {
  std::vector<Eigen::Vector2d> out;
  if (!list.is_array()) Fail(where, ": expected a list of [x, y] points");
  for (const Json& p : list) {
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
      Fail(where, ": expected [x, y] points of two numbers");
    }
    out.emplace_back(p[0].get<double>(), p[1].get<double>());
    if (!out.back().allFinite()) Fail(where, ": a point is not finite");
  }
  return out;
}

// Where a pano's local layout frame sits in the world (metres, z up).
struct Placement {
  Eigen::Matrix3d rotation;  // world from local, directions
  Eigen::Vector2d translation;
  double metres = 1;  // per local unit (camera height = 1)
  double camera_z = 0;
  Eigen::Vector2d Xy(const Eigen::Vector2d& local) const {
    const Eigen::Vector3d w = metres * rotation * Eigen::Vector3d(local.x(), local.y(), 0);
    return translation + w.head<2>();
  }
  double Z(double local_z) const { return camera_z + metres * local_z; }
};

struct Opening {
  Eigen::Vector2d a, b;  // world xy
  double z0, z1;         // world z
};

struct RoomShape {
  std::string name, category;
  std::vector<Eigen::Vector2d> polygon;  // world xy
  double z0 = 0, z1 = 0;                 // floor and ceiling
  std::vector<Opening> openings;
};

class MeshBuilder {
 public:
  explicit MeshBuilder(std::string file) : file_(std::move(file)) {}
  // Fails before `n` more faces would pass limits::kMaxLayoutFaces, naming the file and the room.
  void Reserve(double n, int room) const {
    if (static_cast<double>(face_room.size()) + n > static_cast<double>(limits::kMaxLayoutFaces)) {
      Fail(file_, ": the room layouts make over ", limits::kMaxLayoutFaces,
           " mesh faces (room ", room, " is too large: its floor or walls would need ", n,
           " more); refused");
    }
  }
  // Rectangle o + s u + t v, s, t ∈ [0, 1], facing u × v, cut to at most kMaxEdge.
  void Quad(const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
            int room) {
    const double cu = std::ceil(u.norm() / kMaxEdge), cv = std::ceil(v.norm() / kMaxEdge);
    Reserve(2 * std::max(1.0, cu) * std::max(1.0, cv), room);  // before a vertex is made
    const int nu = std::max(1, static_cast<int>(cu)), nv = std::max(1, static_cast<int>(cv));
    const uint32_t base = static_cast<uint32_t>(mesh.NumVertices());
    for (int j = 0; j <= nv; ++j) {
      for (int i = 0; i <= nu; ++i) Vertex(o + u * (double(i) / nu) + v * (double(j) / nv));
    }
    for (int j = 0; j < nv; ++j) {
      for (int i = 0; i < nu; ++i) {
        const uint32_t a = base + j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
        Triangle(a, b, d, room);
        Triangle(a, d, c, room);
      }
    }
  }
  // A horizontal polygon at height z, facing up or down, ear-clipped then split to kMaxEdge.
  void Polygon(std::vector<Eigen::Vector2d> p, double z, bool up, int room) {
    double area2 = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      const auto& a = p[i];
      const auto& b = p[(i + 1) % p.size()];
      area2 += a.x() * b.y() - b.x() * a.y();
    }
    if (area2 < 0) std::reverse(p.begin(), p.end());  // counter-clockwise from above
    std::vector<size_t> idx(p.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
      return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    };
    while (idx.size() > 3) {
      bool clipped = false;
      for (size_t k = 0; k < idx.size() && !clipped; ++k) {
        const size_t i0 = idx[(k + idx.size() - 1) % idx.size()], i1 = idx[k],
                     i2 = idx[(k + 1) % idx.size()];
        if (cross(p[i0], p[i1], p[i2]) <= 1e-12) continue;  // reflex or flat corner
        bool empty = true;
        for (size_t m : idx) {
          if (m == i0 || m == i1 || m == i2) continue;
          if (cross(p[i0], p[i1], p[m]) >= 0 && cross(p[i1], p[i2], p[m]) >= 0 &&
              cross(p[i2], p[i0], p[m]) >= 0) {
            empty = false;
            break;
          }
        }
        if (!empty) continue;
        Split(p[i0], p[i1], p[i2], z, up, room);
        idx.erase(idx.begin() + static_cast<long>(k));
        clipped = true;
      }
      if (!clipped) break;  // not simple (self-touching): fan what is left
    }
    for (size_t k = 1; k + 1 < idx.size(); ++k)
      Split(p[idx[0]], p[idx[k]], p[idx[k + 1]], z, up, room);
  }

  Mesh mesh;
  std::vector<int> face_room;

 private:
  std::string file_;
  uint32_t Vertex(const Eigen::Vector3d& v) {
    for (int k = 0; k < 3; ++k) mesh.vertices.push_back(static_cast<float>(v[k]));
    return static_cast<uint32_t>(mesh.NumVertices() - 1);
  }
  void Triangle(uint32_t a, uint32_t b, uint32_t c, int room) {
    mesh.faces.insert(mesh.faces.end(), {a, b, c});
    face_room.push_back(room);
  }
  void Split(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, double z,
             bool up, int room) {
    const double longest = std::max({(a - b).norm(), (b - c).norm(), (c - a).norm()});
    if (longest > 2 * kMaxEdge) {
      // Each level halves every edge: 4^levels triangles in all, known before any is made.
      Reserve(std::pow(4.0, std::ceil(std::log2(longest / (2 * kMaxEdge)))), room);
      const Eigen::Vector2d ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
      Split(a, ab, ca, z, up, room);
      Split(ab, b, bc, z, up, room);
      Split(ca, bc, c, z, up, room);
      Split(ab, bc, ca, z, up, room);
      return;
    }
    Reserve(1, room);
    const uint32_t ia = Vertex({a.x(), a.y(), z}), ib = Vertex({b.x(), b.y(), z}),
                   ic = Vertex({c.x(), c.y(), z});
    if (up) {
      Triangle(ia, ib, ic, room);
    } else {
      Triangle(ia, ic, ib, room);
    }
  }
};

// A room's walls, facing into it, with its openings cut out: each opening belongs to the edge
// both its ends lie within 0.15 m of.
void BuildWalls(const RoomShape& r, int room, MeshBuilder* b) {
  double area2 = 0;
  const size_t n = r.polygon.size();
  for (size_t i = 0; i < n; ++i) {
    area2 += r.polygon[i].x() * r.polygon[(i + 1) % n].y() -
             r.polygon[(i + 1) % n].x() * r.polygon[i].y();
  }
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d p = r.polygon[i], q = r.polygon[(i + 1) % n];
    const double length = (q - p).norm();
    if (length < 1e-6) continue;
    const Eigen::Vector2d dir = (q - p) / length;
    struct Cut {
      double a, b, z0, z1;
    };
    std::vector<Cut> cuts;
    for (const Opening& o : r.openings) {
      auto along = [&](const Eigen::Vector2d& x) { return (x - p).dot(dir); };
      auto off = [&](const Eigen::Vector2d& x) {
        return std::abs((x - p).x() * dir.y() - (x - p).y() * dir.x());
      };
      if (off(o.a) > 0.15 || off(o.b) > 0.15) continue;
      double a = std::clamp(along(o.a), 0.0, length), bb = std::clamp(along(o.b), 0.0, length);
      if (a > bb) std::swap(a, bb);
      if (bb - a < 0.05) continue;
      cuts.push_back({a, bb, std::max(o.z0, r.z0), std::min(o.z1, r.z1)});
    }
    std::sort(cuts.begin(), cuts.end(), [](const Cut& x, const Cut& y) { return x.a < y.a; });
    // Walls face into the room. A quad faces u × v, to the right of p → q; the inside is to
    // the left when the polygon runs counter-clockwise from above: then run it q → p.
    auto piece = [&](double a, double bb, double z0, double z1) {
      if (bb - a < 1e-6 || z1 - z0 < 1e-6) return;
      const Eigen::Vector3d o(p.x() + a * dir.x(), p.y() + a * dir.y(), z0);
      const Eigen::Vector3d u = (bb - a) * Eigen::Vector3d(dir.x(), dir.y(), 0);
      const Eigen::Vector3d v(0, 0, z1 - z0);
      if (area2 > 0) {
        b->Quad(o + u, -u, v, room);
      } else {
        b->Quad(o, u, v, room);
      }
    };
    double at = 0;
    for (const Cut& c : cuts) {
      if (c.a > at) piece(at, c.a, r.z0, r.z1);
      piece(std::max(at, c.a), c.b, r.z0, c.z0);  // below (a window's sill)
      piece(std::max(at, c.a), c.b, c.z1, r.z1);  // above (a lintel)
      at = std::max(at, c.b);
    }
    piece(at, length, r.z0, r.z1);
  }
}

}  // namespace

std::string ZindRoomCategory(const std::string& label) {
  std::string l = label;
  for (char& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const auto& [word, category] : ZindLabelTable()) {
    if (l.find(word) != std::string::npos) return category;
  }
  return "";
}

const NameTable& ZindLabelTable() {
  // First match wins: "primary bathroom" is a bathroom, "walk-in closet" a closet.
  static const NameTable table = {
      {"bath", "bathroom"},        {"toilet", "bathroom"},    {"powder", "bathroom"},
      {"closet", "closet"},        {"pantry", "pantry_room"}, {"laundry", "utility_room"},
      {"utility", "utility_room"}, {"garage", "garage"},      {"kitchen", "kitchen"},
      {"dining", "dining_room"},   {"bedroom", "bedroom"},    {"office", "home_office"},
      {"study", "home_office"},    {"living", "living_room"}, {"family", "living_room"},
      {"den", "living_room"},      {"hall", "corridor"},      {"corridor", "corridor"},
      {"stair", "staircase"},      {"entry", "lobby"},        {"foyer", "lobby"},
      {"storage", "storage_room"}, {"gym", "exercise_room"},  {"play", "playroom"}};
  return table;
}

Pose ZindCameraPose(double rotation_deg, const Eigen::Vector2d& world_xy, double camera_z) {
  Pose p;
  p.position = {world_xy.x(), world_xy.y(), camera_z};
  p.rotation = Eigen::Quaterniond(Mirror() * Rot3(rotation_deg) * LocalFromCamera()).normalized();
  return p;
}

double ZindRotationOf(const Pose& pose) {
  // The camera's forward, local +y, is world M·Rot(θ)·(0, 1, 0) = (−sin θ, −cos θ, 0).
  const Eigen::Vector3d f = pose.rotation * Eigen::Vector3d::UnitZ();
  return std::atan2(-f.x(), -f.y()) * 180.0 / M_PI;
}

Eigen::Vector2d ZindPlanFromWorld(const Eigen::Vector2d& world_xy) {
  return {world_xy.x(), -world_xy.y()};
}

Scan ReadZind(const std::string& src, const SourceOptions& options) {
  if (!fs::is_directory(src)) Fail(src, ": not a ZInD home folder (no such directory)");
  std::string home = fs::path(src).lexically_normal().filename().string();
  if (home.empty()) home = fs::path(src).lexically_normal().parent_path().filename();
  Scan scan;
  scan.dir = src;
  scan.name = home;
  scan.json_path = (fs::path(src) / "zind_data.json").string();
  std::ifstream in(scan.json_path);
  if (!in) Fail(scan.json_path, ": not found (a ZInD home holds zind_data.json and panos/)");
  Json root;
  try {
    root = Json::parse(in, json_fields::DepthLimit(scan.json_path));
  } catch (const Json::exception& e) {
    Fail(scan.json_path, ": not valid JSON: ", e.what());
  }
  const std::string& path = scan.json_path;
  const Json& merger = Field(root, "merger", path);
  const Json& scales = Field(root, "scale_meters_per_coordinate", path);
  if (!merger.is_object()) Fail(path, ": merger: expected an object of floors");

  std::vector<RoomShape> rooms;
  double floor_z = 0;
  for (const auto& [floor_id, floor] : merger.items()) {  // floor_01, floor_02, ... in order
    const std::string fwhere = path + ": merger." + floor_id;
    if (!scales.contains(floor_id) || !scales[floor_id].is_number()) {
      // ZInD leaves the scale out where calibration failed: no metres, no mesh.
      scan.notes.push_back(floor_id + ": scale_meters_per_coordinate is null; floor skipped");
      continue;
    }
    const double mpc = scales[floor_id].get<double>();
    if (!(mpc > 0) || !std::isfinite(mpc)) {
      Fail(path, ": scale_meters_per_coordinate.", floor_id, ": expected a positive number");
    }
    double top = floor_z;
    if (!floor.is_object()) Fail(fwhere, ": expected an object of complete rooms");
    for (const auto& [room_id, complete] : floor.items()) {
      bool shaped = false;
      if (!complete.is_object()) {
        Fail(fwhere, ".", room_id, ": expected an object of partial rooms");
      }
      for (const auto& [partial_id, partial] : complete.items()) {
        const std::string pwhere = fwhere + "." + room_id + "." + partial_id;
        if (!partial.is_object()) Fail(pwhere, ": expected an object of panoramas");
        // Primary panoramas first: the annotator drew the room from them.
        std::vector<std::pair<std::string, const Json*>> panos;
        for (const auto& [pano_id, pano] : partial.items()) {
          if (!pano.is_object()) Fail(pwhere, ".", pano_id, ": expected a panorama (an object)");
          if (pano.contains("is_primary") && !pano["is_primary"].is_boolean()) {
            Fail(pwhere, ".", pano_id, ".is_primary: expected true or false");
          }
          panos.emplace_back(pano_id, &pano);
        }
        std::stable_sort(panos.begin(), panos.end(), [](const auto& a, const auto& b) {
          return a.second->value("is_primary", false) > b.second->value("is_primary", false);
        });
        for (const auto& [pano_id, pano_ptr] : panos) {
          const Json& pano = *pano_ptr;
          const std::string where = fwhere + "." + room_id + "." + partial_id + "." + pano_id;
          const Json& t = Field(pano, "floor_plan_transformation", where);
          const std::string twhere = where + ".floor_plan_transformation";
          const double scale = Number(t, "scale", twhere), rotation = Number(t, "rotation", twhere);
          const std::vector<Eigen::Vector2d> tr =
              Points(Json::array({Field(t, "translation", twhere)}), twhere + ".translation");
          if (!(scale > 0)) Fail(twhere, ": scale: expected a positive number");
          const double camera_height = Number(pano, "camera_height", where);
          const double ceiling_height = Number(pano, "ceiling_height", where);
          Placement place;
          place.metres = scale * mpc;
          place.rotation = Mirror() * Rot3(rotation);
          place.translation = mpc * ZindPlanFromWorld(tr[0]);  // the mirror is its own inverse
          place.camera_z = floor_z + camera_height * place.metres;
          top = std::max(top, floor_z + ceiling_height * place.metres);

          ScanCamera cam;
          const Json& image = Field(pano, "image_path", where);
          if (!image.is_string()) Fail(where, ": image_path: expected a string");
          cam.file = image.get<std::string>();
          if (const std::string_view problem = limits::RelativePathProblem(cam.file);
              !problem.empty()) {
            Fail(where, ": image_path '", cam.file, "' ", problem);
          }
          cam.path = (fs::path(src) / cam.file).string();
          cam.name = fs::path(cam.file).stem().string();
          if (!FileExists(cam.path)) {
            scan.notes.push_back(where + ": no panorama " + cam.file + "; skipped");
          } else {
            const ImageHeader h = ReadImageHeader(cam.path);
            cam.width = h.width;
            cam.height = h.height;
            cam.world_from_camera = ZindCameraPose(rotation, place.translation, place.camera_z);
            CheckCamera(cam, where);
            scan.panoramas.push_back(cam);
          }
          if (shaped) continue;
          // The complete room's shape, from its first (primary) panorama's point of view.
          const char* key = pano.contains("layout_complete") ? "layout_complete" : "layout_raw";
          const Json& layout = Field(pano, key, where);
          const std::string lwhere = where + "." + key;
          RoomShape r;
          r.name = floor_id + "_" + room_id;
          const Json& label = pano.contains("label") ? pano["label"] : Json();
          r.category = label.is_string() ? ZindRoomCategory(label.get<std::string>()) : "";
          for (const Eigen::Vector2d& v :
               Points(Field(layout, "vertices", lwhere), lwhere + ".vertices")) {
            r.polygon.push_back(place.Xy(v));
          }
          if (r.polygon.size() < 3) Fail(lwhere, ".vertices: a room needs at least 3 corners");
          r.z0 = floor_z;
          r.z1 = floor_z + ceiling_height * place.metres;
          for (const char* kind : {"doors", "windows", "openings"}) {
            if (!layout.contains(kind)) continue;
            // Triplets: left end, right end, (bottom, top) relative to the camera.
            const std::vector<Eigen::Vector2d> w = Points(layout[kind], lwhere + "." + kind);
            if (w.size() % 3 != 0) {
              Fail(lwhere, ".", kind, ": expected triplets [left, right, [bottom, top]], got ",
                   w.size(), " points");
            }
            for (size_t k = 0; k < w.size(); k += 3) {
              r.openings.push_back({place.Xy(w[k]), place.Xy(w[k + 1]), place.Z(w[k + 2].x()),
                                    place.Z(w[k + 2].y())});
            }
          }
          rooms.push_back(std::move(r));
          shaped = true;
        }
      }
    }
    floor_z = top + kSlab;
  }
  if (rooms.empty()) Fail(path, ": no room with a scale in metres (scale_meters_per_coordinate)");
  if (scan.panoramas.empty()) Fail(path, ": no panorama found under panos/");

  // The mesh, built once per read (deterministic), and the rooms per face.
  MeshBuilder b(path);
  for (size_t i = 0; i < rooms.size(); ++i) {
    b.Polygon(rooms[i].polygon, rooms[i].z0, true, static_cast<int>(i));
    b.Polygon(rooms[i].polygon, rooms[i].z1, false, static_cast<int>(i));
    BuildWalls(rooms[i], static_cast<int>(i), &b);
  }
  SG3D_CHECK(!options.work_dir.empty(), "the ZInD reader needs a work folder");
  const fs::path work = fs::path(options.work_dir) / "zind" / home;
  fs::create_directories(work);
  scan.mesh_file = (work / "mesh.ply").string();
  scan.mesh_path = scan.mesh_file;
  WritePly(b.mesh, scan.mesh_path);
  std::ofstream objects(work / "objects.txt"), labels(work / "rooms.txt");
  for (int r : b.face_room) {
    objects << "-\n";
    labels << rooms[r].name << (rooms[r].category.empty() ? "" : "\t" + rooms[r].category) << "\n";
  }
  if (!objects || !labels) Fail(work.string(), ": cannot write the layouts' label files");
  scan.truth_objects_file = (work / "objects.txt").string();
  scan.truth_rooms_file = (work / "rooms.txt").string();
  scan.notes.push_back("mesh built from " + std::to_string(rooms.size()) +
                       " room layouts: " + std::to_string(b.mesh.NumFaces()) + " faces");
  return scan;
}

}  // namespace sg3d
