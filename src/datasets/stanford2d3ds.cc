// Stanford 2D-3D-S areas (docs/DATASETS.md, "Stanford 2D-3D-S"):
//   3d/semantic.obj   the mesh, z up, its faces labelled by material name
//                     class_instanceNum_roomType_roomNum_areaNum (usemtl groups)
//   pano/pose/camera_<uuid>_<room>_frame_equirectangular_domain_pose.json
//   pano/rgb/camera_<uuid>_<room>_frame_equirectangular_domain_rgb.png
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "geometry/structure.h"
#include "scan/image_header.h"
#include "util/error.h"
#include "util/json_fields.h"

namespace sg3d {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const NameTable& Stanford2d3dsClasses() {
  // The 13 classes; only those COCO names become objects (the others are structure or clutter).
  static const NameTable table = {{"chair", "chair"}, {"sofa", "couch"}, {"table", "dining table"}};
  return table;
}

const NameTable& Stanford2d3dsRoomTypes() {
  // The 11 room types in sg3d's scene categories; conferenceRoom, auditorium and openspace
  // have none, and keep no category rather than a wrong one.
  static const NameTable table = {{"office", "home_office"},    {"hallway", "corridor"},
                                  {"lobby", "lobby"},           {"lounge", "living_room"},
                                  {"pantry", "pantry_room"},    {"storage", "storage_room"},
                                  {"copyRoom", "utility_room"}, {"WC", "bathroom"}};
  return table;
}

Stanford2d3dsLabel ParseStanford2d3dsLabel(const std::string& material) {
  const std::vector<std::string> parts = SplitOn(material, '_');
  Stanford2d3dsLabel label;
  if (parts.size() < 5) return label;
  const size_t n = parts.size();
  for (size_t i = 0; i + 4 < n; ++i) label.cls += (i ? "_" : "") + parts[i];
  label.instance = parts[n - 4];
  label.room_type = parts[n - 3];
  label.room = parts[n - 3] + "_" + parts[n - 2];
  label.valid = label.room_type != "<UNK>";
  return label;
}

namespace {

constexpr const char kPoseSuffix[] = "_domain_pose.json";
constexpr const char kPoseSuffix2[] = "_domain__pose.json";  // the README's spelling

// camera_rt_matrix: 3×4 (or 4×4) rows. Which way it maps is checked against camera_location.
Pose PoseFromJson(const Json& j, const std::string& path, std::string* direction) {
  auto numbers = [&](const Json& a, const char* key, size_t n) {
    std::vector<double> out;
    if (!a.is_array() || a.size() != n) {
      Fail(path, ": ", key, ": expected an array of ", n, " numbers");
    }
    for (const Json& v : a) {
      if (!v.is_number() || !std::isfinite(v.get<double>())) {
        Fail(path, ": ", key, ": expected finite numbers");
      }
      out.push_back(v.get<double>());
    }
    return out;
  };
  if (!j.is_object() || !j.contains("camera_rt_matrix") || !j.contains("camera_location")) {
    Fail(path, ": expected a pose object with camera_rt_matrix and camera_location");
  }
  const Json& rt = j["camera_rt_matrix"];
  if (!rt.is_array() || (rt.size() != 3 && rt.size() != 4)) {
    Fail(path, ": camera_rt_matrix: expected 3 (or 4) rows of 4 numbers");
  }
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  for (int i = 0; i < 3; ++i) {
    const std::vector<double> row = numbers(rt[i], "camera_rt_matrix", 4);
    for (int k = 0; k < 3; ++k) r(i, k) = row[k];
    t[i] = row[3];
  }
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
      r.determinant() < 0) {
    Fail(path, ": camera_rt_matrix: its 3×3 part is not a rotation");
  }
  const std::vector<double> l = numbers(j["camera_location"], "camera_location", 3);
  const Eigen::Vector3d location(l[0], l[1], l[2]);
  // World → camera [R | t] puts the camera at −Rᵀt; camera → world puts it at t.
  const double as_world_to_camera = (-r.transpose() * t - location).norm();
  const double as_camera_to_world = (t - location).norm();
  Pose pose;
  pose.position = location;
  if (as_world_to_camera <= 0.05 && as_world_to_camera <= as_camera_to_world) {
    pose.rotation = Eigen::Quaterniond(r.transpose());
    *direction = "world to camera";
  } else if (as_camera_to_world <= 0.05) {
    pose.rotation = Eigen::Quaterniond(r);
    *direction = "camera to world";
  } else {
    Fail(path, ": camera_rt_matrix and camera_location disagree: the camera is ",
         as_world_to_camera, " m from −Rᵀt (world to camera) and ", as_camera_to_world,
         " m from t (camera to world), expected either within 0.05 m");
  }
  pose.rotation.normalize();
  return pose;
}

std::string StemOf(const std::string& file) {
  for (const char* suffix : {kPoseSuffix2, kPoseSuffix}) {
    const std::string s = suffix;
    if (file.size() > s.size() && file.compare(file.size() - s.size(), s.size(), s) == 0) {
      return file.substr(0, file.size() - s.size());
    }
  }
  return "";
}

}  // namespace

Scan Read2d3ds(const std::string& src, const SourceOptions& options) {
  if (!fs::is_directory(src)) Fail(src, ": not a 2D-3D-S area folder (no such directory)");
  Scan scan;
  scan.dir = src;
  scan.name = fs::path(src).lexically_normal().filename().string();
  if (scan.name.empty()) scan.name = fs::path(src).lexically_normal().parent_path().filename();
  scan.mesh_file = "3d/semantic.obj";
  scan.mesh_path = (fs::path(src) / scan.mesh_file).string();
  if (!fs::exists(scan.mesh_path)) {
    Fail(scan.mesh_path,
         ": not found (a 2D-3D-S area holds 3d/semantic.obj, pano/pose/ and "
         "pano/rgb/)");
  }
  scan.json_path = scan.mesh_path;  // the area's identity: its labelled mesh

  const fs::path pose_dir = fs::path(src) / "pano" / "pose";
  if (!fs::is_directory(pose_dir)) Fail(pose_dir.string(), ": not found (the panoramas' poses)");
  std::vector<fs::path> poses;
  for (const auto& e : fs::directory_iterator(pose_dir)) {
    if (e.is_regular_file() && !StemOf(e.path().filename().string()).empty()) {
      poses.push_back(e.path());
    }
  }
  std::sort(poses.begin(), poses.end());
  std::set<std::string> directions, names;
  for (const fs::path& p : poses) {
    const std::string stem = StemOf(p.filename().string());
    std::ifstream in(p);
    Json j;
    try {
      j = Json::parse(in, json_fields::DepthLimit(p.string()));
    } catch (const Json::exception& e) {
      Fail(p.string(), ": not valid JSON: ", e.what());
    }
    ScanCamera cam;
    // The camera's name is its location's uuid (unique across the dataset), else the stem.
    if (j.is_object() && j.contains("camera_uuid") && j["camera_uuid"].is_string() &&
        !j["camera_uuid"].get<std::string>().empty()) {
      cam.name = j["camera_uuid"].get<std::string>();
    } else {
      cam.name = stem;
    }
    if (!names.insert(cam.name).second) {
      Fail(p.string(), ": camera_uuid '", cam.name, "' is another panorama's too");
    }
    cam.file = "";
    for (const char* rgb : {"_domain_rgb.png", "_domain__rgb.png"}) {
      const fs::path candidate = fs::path(src) / "pano" / "rgb" / (stem + rgb);
      if (FileExists(candidate.string())) {
        cam.file = fs::relative(candidate, src).string();
        cam.path = candidate.string();
      }
    }
    if (cam.file.empty()) {
      scan.notes.push_back(p.string() + ": no panorama pano/rgb/" + stem +
                           "_domain_rgb.png; skipped");
      continue;
    }
    std::string direction;
    cam.world_from_camera = PoseFromJson(j, p.string(), &direction);
    directions.insert(direction);
    const ImageHeader h = ReadImageHeader(cam.path);
    cam.width = h.width;
    cam.height = h.height;
    CheckCamera(cam, p.string());
    scan.panoramas.push_back(std::move(cam));
  }
  if (scan.panoramas.empty()) {
    Fail(pose_dir.string(), ": no pose file with a panorama (expected camera_<uuid>_<room>",
         kPoseSuffix, " and pano/rgb/..._domain_rgb.png)");
  }
  for (const std::string& d : directions) {
    scan.notes.push_back("camera_rt_matrix read as " + d + " (checked against camera_location)");
  }

  // The semantic mesh's materials, per face in file order (polygons fanned as the OBJ
  // reader does): the objects and rooms of the area.
  SG3D_CHECK(!options.work_dir.empty(), "the 2D-3D-S reader needs a work folder");
  const fs::path out = fs::path(options.work_dir) / "2d3ds_annotation";
  fs::create_directories(out);
  std::ifstream obj(scan.mesh_path);
  std::ofstream objects(out / "objects.txt"), rooms(out / "rooms.txt");
  std::string line, object_line = "-\n", room_line = "-\n";
  std::map<std::string, size_t> unknown_classes;
  while (std::getline(obj, line)) {
    if (line.rfind("usemtl", 0) == 0) {
      std::istringstream ls(line.substr(6));
      std::string material;
      ls >> material;
      const Stanford2d3dsLabel l = ParseStanford2d3dsLabel(material);
      object_line = room_line = "-\n";
      if (l.valid) {
        const std::string category = LookupName(Stanford2d3dsRoomTypes(), l.room_type);
        room_line = l.room + (category.empty() ? "" : "\t" + category) + "\n";
        const std::string coco = LookupName(Stanford2d3dsClasses(), l.cls);
        if (!coco.empty()) {
          object_line = l.cls + "_" + l.instance + "_" + l.room + "\t" + coco + "\n";
        } else if (ParseStructureClass(l.cls)) {  // wall, floor, ceiling, door, window
          object_line = l.cls + "_" + l.instance + "_" + l.room + "\t" + l.cls + "\n";
        }
      }
    } else if (line.size() > 2 && line[0] == 'f' && (line[1] == ' ' || line[1] == '\t')) {
      std::istringstream ls(line.substr(1));
      std::string corner;
      int corners = 0;
      while (ls >> corner) ++corners;
      for (int k = 0; k + 2 < corners; ++k) {
        objects << object_line;
        rooms << room_line;
      }
    }
  }
  if (!objects || !rooms) Fail(out.string(), ": cannot write the annotation's label files");
  scan.truth_objects_file = (out / "objects.txt").string();
  for (const auto& [theirs, coco] : Stanford2d3dsClasses()) scan.truth_classes.push_back(coco);
  scan.truth_rooms_file = (out / "rooms.txt").string();
  return scan;
}

}  // namespace sg3d
