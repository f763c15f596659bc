#include "datasets/layouts.h"

#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "db/database.h"
#include "db/readers.h"
#include "scan/mesh_io.h"
#include "scan/scan.h"
#include "sql/layouts_sql.h"
#include "util/error.h"

namespace sg3d {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

struct TruthObject {
  int64_t id = 0, room = 0;
  std::string cls, material;
  Eigen::Vector3d location, size;
  std::optional<double> volume, floor_area, surface_area;  // the attributes stage's
  std::string affordances;                                 // '|'-separated, of its class
};
struct TruthRoom {
  int64_t id = 0;
  std::string category;
  Eigen::Vector3d location, size;
  double floor_area = 0;
  std::optional<double> volume;
};

// What the layouts carry of a synthetic building.
struct Source {
  Scan scan;
  Mesh mesh;
  std::vector<TruthObject> objects;
  std::vector<TruthRoom> rooms;
  std::vector<int64_t> face_object, face_room;  // truth ids per face, 0: none
  std::map<std::string, int64_t> camera_room;
  Json object_voxels = Json::array(), room_voxels = Json::array();  // [id, x, y, z] cell centres
};

Source ReadSynthetic(const std::string& scan_dir) {
  Source s;
  s.scan = ReadScan(scan_dir);
  if (!s.scan.ground_truth_db) Fail(s.scan.json_path, ": a layout needs the scan's gt.db");
  s.mesh = ReadMesh(s.scan.mesh_path);
  auto gt = db::Database::Open(*s.scan.ground_truth_db, db::Database::Mode::kReadOnly);
  db::Statement o = gt->Prepare(sql::kLayoutObjects);
  while (o.Step()) {
    s.objects.push_back({o.Int(0),
                         o.Int(2),
                         o.Text(1),
                         o.Text(3),
                         {o.Double(4), o.Double(5), o.Double(6)},
                         {o.Double(7), o.Double(8), o.Double(9)},
                         o.OptDouble(10),
                         o.OptDouble(11),
                         o.OptDouble(12),
                         o.IsNull(13) ? "" : o.Text(13)});
  }
  db::Statement r = gt->Prepare(sql::kLayoutRooms);
  while (r.Step()) {
    s.rooms.push_back({r.Int(0),
                       r.Text(1),
                       {r.Double(2), r.Double(3), r.Double(4)},
                       {r.Double(5), r.Double(6), r.Double(7)},
                       r.Double(8),
                       r.OptDouble(9)});
  }
  db::Statement v = gt->Prepare(sql::kLayoutVoxels);
  while (v.Step()) {
    (v.Text(0) == "object" ? s.object_voxels : s.room_voxels)
        .push_back({v.Int(1), v.Double(2), v.Double(3), v.Double(4)});
  }
  db::Statement c = gt->Prepare(sql::kLayoutCameraRooms);
  while (c.Step()) s.camera_room[c.Text(0)] = c.Int(1);
  s.face_object.assign(s.mesh.NumFaces(), 0);
  s.face_room.assign(s.mesh.NumFaces(), 0);
  for (const auto& [id, faces] : db::ReadObjectFaces(*gt)) {
    for (uint32_t f : faces) s.face_object.at(f) = id;
  }
  for (const auto& [id, faces] : db::ReadRoomFaces(*gt)) {
    for (uint32_t f : faces) s.face_room.at(f) = id;
  }
  return s;
}

// An OBJ of the mesh with its vertices taken to the file's frame (file_from_world, a signed
// permutation: exact) and, where given, one material name per face (usemtl when it changes).
// %.9g keeps every float32 exactly.
void WriteObj(const Mesh& mesh, const Eigen::Matrix3d& file_from_world, const std::string& path,
              const std::vector<std::string>* materials, const std::string& mtllib) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) Fail(path, ": cannot open for writing");
  std::fprintf(f, "# written by sg3d synth --layout\n");
  if (!mtllib.empty()) std::fprintf(f, "mtllib %s\n", mtllib.c_str());
  for (size_t v = 0; v < mesh.NumVertices(); ++v) {
    float out[3];
    for (int i = 0; i < 3; ++i) {
      out[i] = 0;
      for (int j = 0; j < 3; ++j) {
        if (file_from_world(i, j) != 0) {
          out[i] = static_cast<float>(file_from_world(i, j)) * mesh.vertices[3 * v + j];
        }
      }
    }
    std::fprintf(f, "v %.9g %.9g %.9g\n", out[0], out[1], out[2]);
  }
  const std::string* current = nullptr;
  for (size_t t = 0; t < mesh.NumFaces(); ++t) {
    if (materials && (!current || *current != (*materials)[t])) {
      current = &(*materials)[t];
      std::fprintf(f, "usemtl %s\n", current->c_str());
    }
    std::fprintf(f, "f %u %u %u\n", mesh.faces[3 * t] + 1, mesh.faces[3 * t + 1] + 1,
                 mesh.faces[3 * t + 2] + 1);
  }
  if (std::fclose(f) != 0) Fail(path, ": write failed");
}

// The panorama re-encoded as PNG: the decoded pixels, unchanged.
void WritePng(const std::string& from, const std::string& to) {
  const cv::Mat image = cv::imread(from, cv::IMREAD_COLOR);
  if (image.empty()) Fail(from, ": cannot read panorama");
  fs::create_directories(fs::path(to).parent_path());
  if (!cv::imwrite(to, image)) Fail(to, ": cannot write panorama");
}

void WriteJson(const Json& j, const std::string& path) {
  std::ofstream out(path);
  out << j.dump(1) << "\n";
  if (!out) Fail(path, ": write failed");
}

Json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Euler angles 'sxyz' (static axes; R = Rz(c) Ry(b) Rx(a)), as the 3D Scene Graph stores its
// camera rotations.
Eigen::Vector3d EulerSxyz(const Eigen::Matrix3d& r) {
  return {std::atan2(r(2, 1), r(2, 2)), std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0))),
          std::atan2(r(1, 0), r(0, 0))};
}

LayoutResult WriteGibson(const Source& s, const fs::path& root) {
  const std::string model = "Synthville";
  const fs::path dir = root / model;
  fs::create_directories(dir / "pano" / "rgb");
  WriteObj(s.mesh, GibsonWorldFromMesh().transpose(), (dir / "mesh.obj").string(), nullptr, "");
  std::ofstream poses(dir / "camera_poses.csv");
  Json cameras = Json::array();
  for (size_t i = 0; i < s.scan.panoramas.size(); ++i) {
    const ScanCamera& cam = s.scan.panoramas[i];
    const Eigen::Quaterniond q = Sg3dPoseToGibson(cam.world_from_camera);
    const Eigen::Vector3d& p = cam.world_from_camera.position;
    char line[512];
    std::snprintf(line, sizeof line, "%s,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                  cam.name.c_str(), p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
    poses << line;
    WritePng(cam.path, (dir / GibsonPanoramaFile(cam.name)).string());
    const auto room = s.camera_room.find(cam.name);
    cameras.push_back({{"id", i + 1},
                       {"name", cam.name},
                       {"location", Vec(p)},
                       {"rotation", Vec(EulerSxyz(q.toRotationMatrix()))},
                       {"resolution", {cam.height, cam.width}},
                       {"parent_room", room == s.camera_room.end() ? 0 : room->second}});
  }
  if (!poses) Fail((dir / "camera_poses.csv").string(), ": write failed");

  // The annotation, in the release's structure (scripts/sg3d_npz.py write).
  Json spec;
  Eigen::Vector3d lo, hi;
  s.mesh.Bounds(&lo, &hi);
  spec["bounds"] = {Vec(lo), Vec(hi)};
  spec["building"] = {{"name", model}, {"num_floors", 1}, {"function", "residential"}};
  spec["object_of_face"] = s.face_object;
  spec["room_of_face"] = s.face_room;
  spec["rooms"] = Json::array();
  for (const TruthRoom& r : s.rooms) {
    Json j = {{"id", r.id},
              {"location", Vec(r.location)},
              {"size", Vec(r.size)},
              {"floor_area", r.floor_area}};
    j["scene_category"] = r.category.empty() ? Json() : Json(r.category);
    if (r.volume) j["volume"] = *r.volume;
    spec["rooms"].push_back(j);
  }
  spec["objects"] = Json::array();
  for (const TruthObject& o : s.objects) {
    Json j = {{"id", o.id},
              {"class", o.cls},
              {"location", Vec(o.location)},
              {"size", Vec(o.size)},
              {"parent_room", o.room}};
    j["material"] = o.material.empty() ? Json::array() : Json::array({o.material});
    if (o.volume) j["volume"] = *o.volume;
    if (o.floor_area) j["floor_area"] = *o.floor_area;
    if (o.surface_area) j["surface_coverage"] = *o.surface_area;
    j["action_affordance"] = Json::array();
    std::stringstream a(o.affordances);
    for (std::string part; std::getline(a, part, '|');) j["action_affordance"].push_back(part);
    spec["objects"].push_back(j);
  }
  spec["object_voxels"] = s.object_voxels;
  spec["room_voxels"] = s.room_voxels;
  spec["cameras"] = cameras;
  const fs::path spec_path = root / "annotation_spec.json";
  WriteJson(spec, spec_path.string());
  const std::string npz = (dir / ("3DSceneGraph_" + model + ".npz")).string();
  RunNpzHelper({"write", spec_path.string(), npz}, npz);
  fs::remove(spec_path);
  return {dir.string(), s.scan.panoramas.size(), s.objects.size(), s.rooms.size()};
}

std::string Lookup2d3ds(const std::vector<std::pair<std::string, std::string>>& table,
                        const std::string& sg3d_name, const std::string& otherwise) {
  for (const auto& [theirs, ours] : table) {
    if (ours == sg3d_name) return theirs;
  }
  return otherwise;
}

LayoutResult Write2d3ds(const Source& s, const fs::path& root) {
  const fs::path dir = root / "area_1";
  fs::create_directories(dir / "3d");
  fs::create_directories(dir / "pano" / "pose");
  fs::create_directories(dir / "pano" / "rgb");
  // Rooms: roomType_roomNum, numbered per type; categories with no 2D-3D-S type become
  // openspace (which maps to no category).
  std::map<int64_t, std::string> room_name;
  std::map<std::string, int> per_type;
  for (const TruthRoom& r : s.rooms) {
    const std::string type = Lookup2d3ds(Stanford2d3dsRoomTypes(), r.category, "openspace");
    room_name[r.id] = type + "_" + std::to_string(++per_type[type]);
  }
  // Objects: class_instance within their room; classes 2D-3D-S lacks are its clutter.
  std::map<int64_t, std::string> object_label;
  std::map<std::string, int> per_class_room;
  for (const TruthObject& o : s.objects) {
    const std::string cls = Lookup2d3ds(Stanford2d3dsClasses(), o.cls, "clutter");
    const std::string room = room_name.count(o.room) ? room_name[o.room] : "<UNK>_0";
    object_label[o.id] =
        cls + "_" + std::to_string(++per_class_room[cls + "|" + room]) + "_" + room + "_1";
  }
  std::vector<std::string> materials(s.mesh.NumFaces());
  std::map<std::string, int> structure;
  for (size_t f = 0; f < s.mesh.NumFaces(); ++f) {
    if (s.face_object[f]) {
      materials[f] = object_label[s.face_object[f]];
      continue;
    }
    const auto room = room_name.find(s.face_room[f]);
    if (room == room_name.end()) {
      materials[f] = "<UNK>_0_<UNK>_0_0";
      continue;
    }
    const double nz = s.mesh.FaceNormal(f).z();
    const char* cls = nz > 0.9 ? "floor" : nz < -0.9 ? "ceiling" : "wall";
    materials[f] = std::string(cls) + "_1_" + room->second + "_1";
  }
  WriteObj(s.mesh, Eigen::Matrix3d::Identity(), (dir / "3d" / "semantic.obj").string(), &materials,
           "semantic.mtl");
  {
    std::ofstream mtl(dir / "3d" / "semantic.mtl");
    std::map<std::string, int> seen;
    for (const std::string& m : materials) {
      if (seen.emplace(m, static_cast<int>(seen.size())).second) {
        const int k = static_cast<int>(seen.size());
        mtl << "newmtl " << m << "\nKd " << (k % 7) / 7.0 << " " << (k % 11) / 11.0 << " "
            << (k % 13) / 13.0 << "\n";
      }
    }
  }
  for (const ScanCamera& cam : s.scan.panoramas) {
    const auto room = s.camera_room.find(cam.name);
    const std::string room_tag = room != s.camera_room.end() && room_name.count(room->second)
                                     ? room_name[room->second]
                                     : std::string("<UNK>_0");
    const std::string stem = "camera_" + cam.name + "_" + room_tag + "_frame_equirectangular";
    WritePng(cam.path, (dir / "pano" / "rgb" / (stem + "_domain_rgb.png")).string());
    // camera_rt_matrix is world → camera (OpenCV axes): [Rᵀ | −Rᵀc].
    const Eigen::Matrix3d r = cam.world_from_camera.rotation.toRotationMatrix();
    const Eigen::Matrix3d rt = r.transpose();
    const Eigen::Vector3d t = -rt * cam.world_from_camera.position;
    Json m = Json::array();
    for (int i = 0; i < 3; ++i) m.push_back({rt(i, 0), rt(i, 1), rt(i, 2), t[i]});
    const double f = cam.height / 2.0;  // a nominal 90° K, as the dataset's panoramas carry
    Json pose = {
        {"camera_k_matrix", {{f, 0, cam.width / 2.0}, {0, f, cam.height / 2.0}, {0, 0, 1}}},
        {"field_of_view_rads", M_PI / 2},
        {"camera_original_rotation", Vec(EulerSxyz(r))},
        {"rotation_from_original_to_point", {0, 0, 0}},
        {"point_uuid", cam.name},
        {"camera_location", Vec(cam.world_from_camera.position)},
        {"frame_num", 0},
        {"camera_rt_matrix", m},
        {"final_camera_rotation", Vec(EulerSxyz(r))},
        {"camera_uuid", cam.name},
        {"room", room_tag + "_1"}};
    WriteJson(pose, (dir / "pano" / "pose" / (stem + "_domain_pose.json")).string());
  }
  return {dir.string(), s.scan.panoramas.size(), s.objects.size(), s.rooms.size()};
}

std::string Hashed(std::string s) {  // .house labels write spaces as '#'
  for (char& c : s) {
    if (c == ' ') c = '#';
  }
  return s;
}

// The six skybox faces of a panorama: each face pixel samples the panorama along its ray.
void WriteSkybox(const ScanCamera& cam, const fs::path& dir) {
  const cv::Mat pano = cv::imread(cam.path, cv::IMREAD_COLOR);
  if (pano.empty()) Fail(cam.path, ": cannot read panorama");
  const int s = pano.cols / 4;
  const EquirectangularModel model(pano.cols, pano.rows);
  for (int k = 0; k < 6; ++k) {
    const Eigen::Matrix3d to_pano = MatterportSkyboxFromPanorama(k).transpose();
    cv::Mat map_x(s, s, CV_32F), map_y(s, s, CV_32F);
    for (int v = 0; v < s; ++v) {
      for (int u = 0; u < s; ++u) {
        const Eigen::Vector3d d(((u + 0.5) - 0.5 * s) / (0.5 * s),
                                ((v + 0.5) - 0.5 * s) / (0.5 * s), 1.0);
        const Eigen::Vector2d px = model.RayToPixel(to_pano * d);
        map_x.at<float>(v, u) = static_cast<float>(px.x() - 0.5);
        map_y.at<float>(v, u) = static_cast<float>(std::clamp(px.y() - 0.5, 0.0, pano.rows - 1.0));
      }
    }
    cv::Mat face;
    cv::remap(pano, face, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_WRAP);
    const fs::path out = dir / (cam.name + "_skybox" + std::to_string(k) + "_sami.jpg");
    if (!cv::imwrite(out.string(), face, {cv::IMWRITE_JPEG_QUALITY, 95})) {
      Fail(out.string(), ": cannot write skybox image");
    }
  }
}

// The .house file's panorama (P) and image (I) records, as MatterportCameras writes them.
struct MatterportImages {
  std::ostringstream panoramas, images;
  size_t count = 0;
};

// Each panorama as Matterport's 18 undistorted images (their .conf file) and its skybox.
void MatterportCameras(const Source& s, const std::map<int64_t, int>& region_of_room,
                       const fs::path& dir, const std::string& house, MatterportImages* images) {
  MatterportImages& out = *images;
  // The cameras: 3 tilts × 6 yaws per panorama, all at its centre; i1_5 is the skybox's.
  const double fx = 1075.0, cx = 629.5, cy = 522.5;
  std::ostringstream conf;
  conf << "dataset matterport\nn_images " << 18 * s.scan.panoramas.size()
       << "\ndepth_directory undistorted_depth_images\ncolor_directory undistorted_color_images\n";
  for (size_t p = 0; p < s.scan.panoramas.size(); ++p) {
    const ScanCamera& cam = s.scan.panoramas[p];
    const Eigen::Matrix3d i15 = MatterportI15ToWorld(cam.world_from_camera);
    const Eigen::Vector3d& c = cam.world_from_camera.position;
    const auto room = s.camera_room.find(cam.name);
    const int region = room != s.camera_room.end() && region_of_room.count(room->second)
                           ? region_of_room.at(room->second)
                           : -1;
    char line[256];
    std::snprintf(line, sizeof line, "P  %s  %zu %d 0  %.9f %.9f %.9f  0 0 0 0 0\n",
                  cam.name.c_str(), p, region, c.x(), c.y(), c.z());
    out.panoramas << line;
    for (int tilt = 0; tilt < 3; ++tilt) {
      conf << "intrinsics_matrix " << fx << " 0 " << cx << "  0 " << fx << " " << cy << "  0 0 1\n";
      for (int yaw = 0; yaw < 6; ++yaw) {
        // About the Matterport camera's own axes: y (up) for the yaw, x for the tilt.
        const Eigen::Matrix3d r =
            i15 * Eigen::AngleAxisd((yaw - 5) * M_PI / 3, Eigen::Vector3d::UnitY()).matrix() *
            Eigen::AngleAxisd((1 - tilt) * M_PI / 6, Eigen::Vector3d::UnitX()).matrix();
        Eigen::Matrix4d ctw = Eigen::Matrix4d::Identity();
        ctw.block<3, 3>(0, 0) = r;
        ctw.block<3, 1>(0, 3) = c;
        const std::string stem =
            cam.name + "_%c" + std::to_string(tilt) + "_" + std::to_string(yaw);
        char depth[128], color[128];
        std::snprintf(depth, sizeof depth, stem.c_str(), 'd');
        std::snprintf(color, sizeof color, stem.c_str(), 'i');
        conf << "scan " << depth << ".png " << color << ".jpg";
        for (int k = 0; k < 16; ++k) conf << " " << std::setprecision(17) << ctw(k / 4, k % 4);
        conf << "\n";
        const Eigen::Matrix4d wtc = ctw.inverse();
        out.images << "I  " << out.count++ << " " << p << "  " << cam.name << "  " << tilt << " "
                   << yaw << " ";
        for (int k = 0; k < 16; ++k)
          out.images << " " << std::setprecision(17) << wtc(k / 4, k % 4);
        out.images << "  " << fx << " 0 " << cx << " 0 " << fx << " " << cy << " 0 0 1  1280 1024  "
                   << c.x() << " " << c.y() << " " << c.z() << "  0 0 0 0 0\n";
      }
    }
    WriteSkybox(cam, dir / "matterport_skybox_images");
  }
  {
    std::ofstream out(dir / "undistorted_camera_parameters" / (house + ".conf"));
    out << conf.str();
    if (!out) Fail(house, ".conf: write failed");
  }
}

LayoutResult WriteMatterport(const Source& s, const fs::path& root) {
  const std::string house = "synthHouse1";
  const fs::path dir = root / house;
  for (const char* sub :
       {"house_segmentations", "undistorted_camera_parameters", "matterport_skybox_images"}) {
    fs::create_directories(dir / sub);
  }
  // Regions: one per true room, labelled by the region code of its category ('z': other).
  std::map<int64_t, int> region_of_room;
  std::vector<std::string> region_lines;
  for (const TruthRoom& r : s.rooms) {
    std::string code = "z";
    for (const auto& [c, category] : MatterportRegionTable()) {
      if (category == r.category) {
        code = c;
        break;
      }
    }
    const Eigen::Vector3d lo = r.location - 0.5 * r.size, hi = r.location + 0.5 * r.size;
    char line[512];
    std::snprintf(
        line, sizeof line,
        "R  %zu %d 0 0  %s  %.6f %.6f %.6f  %.6f %.6f %.6f  %.6f %.6f %.6f  %.6f  0 0 0 0\n",
        region_lines.size(), 0, code.c_str(), r.location.x(), r.location.y(), lo.z(), lo.x(),
        lo.y(), lo.z(), hi.x(), hi.y(), hi.z(), r.size.z());
    region_of_room[r.id] = static_cast<int>(region_lines.size());
    region_lines.push_back(line);
  }
  // Categories: one per class used, and the structure's "wall".
  std::vector<std::pair<std::string, std::string>> categories;  // (raw label, mpcat40)
  auto category_of = [&](const std::string& raw, const std::string& mpcat40) {
    for (size_t i = 0; i < categories.size(); ++i) {
      if (categories[i].first == raw) return static_cast<int>(i);
    }
    categories.emplace_back(raw, mpcat40);
    return static_cast<int>(categories.size() - 1);
  };
  // Objects: the true ones, then per room the structure (walls, floor, ceiling) as one "wall".
  struct HouseObject {
    int region, category;
    Eigen::Vector3d location, size;
  };
  std::vector<HouseObject> objects;
  std::map<int64_t, int> object_of_truth;
  for (const TruthObject& o : s.objects) {
    std::string mpcat40 = "objects";
    for (const auto& [m, coco] : MatterportMpcat40Table()) {
      if (coco == o.cls) mpcat40 = m;
    }
    const auto room = region_of_room.find(o.room);
    object_of_truth[o.id] = static_cast<int>(objects.size());
    objects.push_back({room == region_of_room.end() ? -1 : room->second,
                       category_of(o.cls, mpcat40), o.location, o.size});
  }
  std::map<int, int> structure_of_region;
  for (const auto& [room, region] : region_of_room) {
    structure_of_region[region] = static_cast<int>(objects.size());
    objects.push_back(
        {region, category_of("wall", "wall"), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  }
  // One segment per object (id = index + 1); each face's segment, object and category.
  Mesh mesh = s.mesh;
  auto& material = mesh.face_properties["face_material"];
  auto& segment = mesh.face_properties["face_segment"];
  auto& category = mesh.face_properties["face_category"];
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    int o = -1;
    if (s.face_object[f]) {
      o = object_of_truth.at(s.face_object[f]);
    } else if (region_of_room.count(s.face_room[f])) {
      o = structure_of_region.at(region_of_room.at(s.face_room[f]));
    }
    material.push_back(o < 0 ? -1 : o + 1);
    segment.push_back(o);
    category.push_back(o < 0 ? -1 : objects[o].category + 1);
  }
  WritePly(mesh, (dir / "house_segmentations" / (house + ".ply")).string(),
           PlyFormat::kBinaryLittleEndian, {"face_material", "face_segment", "face_category"});

  MatterportImages cameras;
  MatterportCameras(s, region_of_room, dir, house, &cameras);
  std::ostringstream &panoramas = cameras.panoramas, &images = cameras.images;
  const size_t image_index = cameras.count;

  Eigen::Vector3d lo, hi;
  s.mesh.Bounds(&lo, &hi);
  std::ofstream h(dir / "house_segmentations" / (house + ".house"));
  h << std::setprecision(9) << "ASCII 1.1\n";
  h << "H  " << house << "  house  " << image_index << " " << s.scan.panoramas.size() << " 0 0 "
    << objects.size() << " " << objects.size() << " " << categories.size() << " "
    << region_lines.size() << " 0 1  0 0 0 0 0  " << lo.x() << " " << lo.y() << " " << lo.z() << " "
    << hi.x() << " " << hi.y() << " " << hi.z() << "  0 0 0 0 0\n";
  h << "L  0 " << region_lines.size() << "  -  " << 0.5 * (lo.x() + hi.x()) << " "
    << 0.5 * (lo.y() + hi.y()) << " " << lo.z() << "  " << lo.x() << " " << lo.y() << " " << lo.z()
    << " " << hi.x() << " " << hi.y() << " " << hi.z() << "  0 0 0 0 0\n";
  for (const std::string& r : region_lines) h << r;
  h << panoramas.str() << images.str();
  for (size_t c = 0; c < categories.size(); ++c) {
    h << "C  " << c << "  " << c + 1 << " " << Hashed(categories[c].first) << "  " << c + 1 << " "
      << Hashed(categories[c].second) << "  0 0 0 0 0\n";
  }
  for (size_t o = 0; o < objects.size(); ++o) {
    const HouseObject& ob = objects[o];
    h << "O  " << o << " " << ob.region << " " << ob.category << "  " << ob.location.x() << " "
      << ob.location.y() << " " << ob.location.z() << "  1 0 0  0 1 0  " << 0.5 * ob.size.x() << " "
      << 0.5 * ob.size.y() << " " << 0.5 * ob.size.z() << "  0 0 0 0 0 0 0 0\n";
  }
  for (size_t o = 0; o < objects.size(); ++o) {
    h << "E  " << o << " " << o << " " << o + 1 << "  0  0 0 0  0 0 0 0 0 0  0 0 0 0 0\n";
  }
  if (!h) Fail(house, ".house: write failed");
  return {dir.string(), s.scan.panoramas.size(), s.objects.size(), s.rooms.size()};
}

// ZInD's room labels are free text: the word each scene category is written as (one the
// reader maps back; categories ZInD's homes lack are "other").
std::string ZindLabelOf(const std::string& category) {
  static const std::map<std::string, std::string> words = {{"bathroom", "bathroom"},
                                                           {"bedroom", "bedroom"},
                                                           {"kitchen", "kitchen"},
                                                           {"living_room", "living room"},
                                                           {"dining_room", "dining room"},
                                                           {"corridor", "hallway"},
                                                           {"home_office", "office"},
                                                           {"closet", "closet"},
                                                           {"utility_room", "laundry"},
                                                           {"pantry_room", "pantry"},
                                                           {"garage", "garage"},
                                                           {"staircase", "stairs"},
                                                           {"lobby", "entry"},
                                                           {"storage_room", "storage"},
                                                           {"exercise_room", "gym"},
                                                           {"playroom", "playroom"}};
  const auto it = words.find(category);
  return it == words.end() ? "other" : it->second;
}

LayoutResult WriteZind(const Source& s, const fs::path& root) {
  const fs::path dir = root / "000";
  fs::create_directories(dir / "panos");
  std::ifstream plan_file(s.scan.dir + "/plan.json");
  if (!plan_file) Fail(s.scan.dir, "/plan.json: cannot open (sg3d synth writes it)");
  const Json plan = Json::parse(plan_file);
  const double wall = plan["wall"].get<double>(), door = plan["door_height"].get<double>();
  const double ceiling = plan["ceiling_height"].get<double>();
  const double mpc = 0.5;  // metres per plan coordinate
  std::map<std::string, std::vector<const ScanCamera*>> cameras_of_room;
  // gt.db's rooms are the plan's in order: room id i + 1 is room_<i>.
  for (const auto& [name, room] : s.camera_room) {
    for (const ScanCamera& c : s.scan.panoramas) {
      if (c.name == name && room > 0)
        cameras_of_room["room_" + std::to_string(room - 1)].push_back(&c);
    }
  }
  Json merger = Json::object(), scales = Json::object();
  size_t panos = 0, rooms = 0;
  for (size_t i = 0; i < plan["rooms"].size(); ++i) {
    const Json& r = plan["rooms"][i];
    const std::string name = r["name"].get<std::string>();
    const auto cams = cameras_of_room.find(name);
    if (cams == cameras_of_room.end()) continue;  // ZInD has rooms only where it has panoramas
    char floor[32], complete[48], partial[48];
    std::snprintf(floor, sizeof floor, "floor_%02d", r["floor"].get<int>() + 1);
    std::snprintf(complete, sizeof complete, "complete_room_%02zu", i + 1);
    std::snprintf(partial, sizeof partial, "partial_room_%02zu", i + 1);
    scales[floor] = mpc;
    const double z0 = r["z0"].get<double>();
    const double x0 = r["rect"][0].get<double>() + wall, y0 = r["rect"][1].get<double>() + wall,
                 x1 = r["rect"][2].get<double>() - wall, y1 = r["rect"][3].get<double>() - wall;
    for (size_t k = 0; k < cams->second.size(); ++k) {
      const ScanCamera& cam = *cams->second[k];
      const Eigen::Vector3d& p = cam.world_from_camera.position;
      const double h = p.z() - z0;  // m: the unit of this panorama's local frame
      const double theta = ZindRotationOf(cam.world_from_camera);
      const double scale = h / mpc;
      const Eigen::Vector2d t = ZindPlanFromWorld(p.head<2>()) / mpc;
      const Eigen::Matrix2d rot = Eigen::Rotation2Dd(theta * M_PI / 180).toRotationMatrix();
      auto local = [&](double x, double y) {
        const Eigen::Vector2d l = rot.transpose() * (ZindPlanFromWorld({x, y}) / mpc - t) / scale;
        return Json::array({l.x(), l.y()});
      };
      Json layout;
      layout["vertices"] = {local(x0, y0), local(x1, y0), local(x1, y1), local(x0, y1)};
      layout["doors"] = Json::array();
      for (const Json& d : r["doors"]) {
        const int edge = d["edge"].get<int>();
        const double a = d["a"].get<double>(), b = d["b"].get<double>();
        const double e = edge == 0 ? x0 : edge == 1 ? x1 : edge == 2 ? y0 : y1;
        if (edge < 2) {
          layout["doors"].push_back(local(e, a));
          layout["doors"].push_back(local(e, b));
        } else {
          layout["doors"].push_back(local(a, e));
          layout["doors"].push_back(local(b, e));
        }
        layout["doors"].push_back({(z0 - p.z()) / h, (z0 + door - p.z()) / h});
      }
      layout["windows"] = Json::array();
      layout["openings"] = Json::array();
      layout["internal"] = Json::array();
      char image[160];
      std::snprintf(image, sizeof image, "panos/%s_%s_pano_%zu.jpg", floor, partial, panos + 1);
      fs::copy_file(cam.path, dir / image, fs::copy_options::overwrite_existing);
      Json pano = {{"label", ZindLabelOf(r["category"].get<std::string>())},
                   {"is_primary", k == 0},
                   {"is_inside", true},
                   {"is_ceiling_flat", true},
                   {"ceiling_height", ceiling / h},
                   {"camera_height", 1.0},
                   {"floor_number", r["floor"].get<int>()},
                   {"image_path", image},
                   {"layout_raw", layout},
                   {"layout_complete", layout},
                   {"layout_visible", layout},
                   {"floor_plan_transformation",
                    {{"translation", {t.x(), t.y()}}, {"rotation", theta}, {"scale", scale}}}};
      merger[floor][complete][partial]["pano_" + std::to_string(++panos)] = pano;
    }
    ++rooms;
  }
  Json root_json = {{"scale_meters_per_coordinate", scales},
                    {"merger", merger},
                    {"redraw", Json::object()},
                    {"floorplan_to_redraw_transformation", Json::object()}};
  WriteJson(root_json, (dir / "zind_data.json").string());
  return {dir.string(), panos, 0, rooms};
}

}  // namespace

LayoutResult WriteGibsonLayout(const std::string& scan_dir, const std::string& out_dir) {
  return WriteGibson(ReadSynthetic(scan_dir), out_dir);
}
LayoutResult Write2d3dsLayout(const std::string& scan_dir, const std::string& out_dir) {
  return Write2d3ds(ReadSynthetic(scan_dir), out_dir);
}
LayoutResult WriteMatterportLayout(const std::string& scan_dir, const std::string& out_dir) {
  return WriteMatterport(ReadSynthetic(scan_dir), out_dir);
}
LayoutResult WriteZindLayout(const std::string& scan_dir, const std::string& out_dir) {
  return WriteZind(ReadSynthetic(scan_dir), out_dir);
}

namespace {

// The synthetic scan of a posed-image layout, which must have a walk's frames.
Scan ReadWalk(const std::string& scan_dir, const char* layout) {
  Scan scan = ReadScan(scan_dir);
  if (scan.images.empty()) {
    Fail(scan.json_path, ": the ", layout,
         " layout holds posed pinhole images, and this scan has "
         "none (synth --walk N)");
  }
  return scan;
}

}  // namespace

LayoutResult WriteNerfstudioLayout(const std::string& scan_dir, const std::string& out_dir) {
  const Scan scan = ReadWalk(scan_dir, "nerfstudio");
  const fs::path dir = fs::path(out_dir) / "capture";
  fs::create_directories(dir / "images");
  fs::copy_file(scan.mesh_path, dir / "mesh.ply", fs::copy_options::overwrite_existing);
  // One lens for all (the walk's), at the top as ns-process-data writes it.
  const ScanCamera& first = scan.images.front();
  const PinholeIntrinsics& k = *first.intrinsics;
  Json root = {{"camera_model", "OPENCV"},
               {"fl_x", k.fx},
               {"fl_y", k.fy},
               {"cx", k.cx},
               {"cy", k.cy},
               {"w", first.width},
               {"h", first.height},
               {"k1", k.distortion.k1},
               {"k2", k.distortion.k2},
               {"p1", k.distortion.p1},
               {"p2", k.distortion.p2}};
  Json frames = Json::array();
  for (const ScanCamera& cam : scan.images) {
    const std::string image = "images/" + cam.name + fs::path(cam.path).extension().string();
    fs::copy_file(cam.path, dir / image, fs::copy_options::overwrite_existing);
    const Eigen::Matrix4d t = Sg3dPoseToNerfstudio(cam.world_from_camera);
    Json m = Json::array();
    for (int r = 0; r < 4; ++r) m.push_back({t(r, 0), t(r, 1), t(r, 2), t(r, 3)});
    Json frame = {{"file_path", image}, {"transform_matrix", m}};
    // Depth as nerfstudio's dataparser reads it: depth_file_path per frame, in millimetres
    // (its depth_unit_scale_factor defaults to 1e-3).
    if (fs::exists(DepthPathOf(cam.path))) {
      const std::string depth = "depth/" + cam.name + ".png";
      fs::create_directories(dir / "depth");
      fs::copy_file(DepthPathOf(cam.path), dir / depth, fs::copy_options::overwrite_existing);
      frame["depth_file_path"] = depth;
    }
    frames.push_back(std::move(frame));
  }
  root["frames"] = frames;
  WriteJson(root, (dir / "transforms.json").string());
  return {dir.string(), 0, 0, 0};
}

namespace {

// The walk as ScanNet distributes a scan: one .sens file as SensorData.py's load() reads it
// (version 4; the colour frames' JPEG bytes as they are, depth as zlib-compressed 16-bit
// millimetres, poses and K as float32). `k` is ScanNet's colour K (pixel centres on integers).
void WriteSens(const Scan& scan, const Eigen::Matrix4d& k, const fs::path& path) {
  std::ofstream out(path, std::ios::binary);
  auto put = [&out](const auto& v) { out.write(reinterpret_cast<const char*>(&v), sizeof v); };
  auto matrix = [&put](const Eigen::Matrix4d& m) {
    for (int i = 0; i < 16; ++i) put(static_cast<float>(m(i / 4, i % 4)));
  };
  const std::string sensor = "sg3d synth";
  const ScanCamera& first = scan.images.front();
  put(uint32_t{4});
  put(static_cast<uint64_t>(sensor.size()));
  out.write(sensor.data(), static_cast<std::streamsize>(sensor.size()));
  matrix(k), matrix(Eigen::Matrix4d::Identity()), matrix(k), matrix(Eigen::Matrix4d::Identity());
  put(int32_t{2}), put(int32_t{1});  // jpeg colour, zlib_ushort depth
  put(static_cast<uint32_t>(first.width)), put(static_cast<uint32_t>(first.height));
  put(static_cast<uint32_t>(first.width)), put(static_cast<uint32_t>(first.height));
  put(1000.0f);  // depth_shift: millimetres
  put(static_cast<uint64_t>(scan.images.size()));
  std::vector<uint16_t> depth(static_cast<size_t>(first.width) * first.height);
  for (size_t i = 0; i < scan.images.size(); ++i) {
    const ScanCamera& cam = scan.images[i];
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    t.block<3, 3>(0, 0) = cam.world_from_camera.rotation.toRotationMatrix();
    t.block<3, 1>(0, 3) = cam.world_from_camera.position;
    matrix(t);
    put(static_cast<uint64_t>(i * 33333)), put(static_cast<uint64_t>(i * 33333));  // 30 Hz, µs
    std::ifstream jpeg(cam.path, std::ios::binary);
    const std::string colour((std::istreambuf_iterator<char>(jpeg)), {});
    if (colour.empty()) Fail(cam.path, ": cannot read the frame");
    std::fill(depth.begin(), depth.end(), 0);
    if (fs::exists(DepthPathOf(cam.path))) {
      const cv::Mat d = cv::imread(DepthPathOf(cam.path), cv::IMREAD_UNCHANGED);
      if (d.type() != CV_16UC1 || d.cols != cam.width || d.rows != cam.height) {
        Fail(DepthPathOf(cam.path), ": expected a 16-bit depth image of the frame's size");
      }
      for (int y = 0; y < d.rows; ++y) {
        for (int x = 0; x < d.cols; ++x) depth[y * d.cols + x] = d.at<uint16_t>(y, x);
      }
    }
    uLongf packed_size = compressBound(depth.size() * 2);
    std::vector<Bytef> packed(packed_size);
    if (compress(packed.data(), &packed_size, reinterpret_cast<const Bytef*>(depth.data()),
                 depth.size() * 2) != Z_OK) {
      Fail(path.string(), ": zlib could not compress frame ", i, "'s depth");
    }
    put(static_cast<uint64_t>(colour.size())), put(static_cast<uint64_t>(packed_size));
    out.write(colour.data(), static_cast<std::streamsize>(colour.size()));
    out.write(reinterpret_cast<const char*>(packed.data()),
              static_cast<std::streamsize>(packed_size));
  }
  if (!out) Fail(path.string(), ": write failed");
}

}  // namespace

LayoutResult WriteScannetLayout(const std::string& scan_dir, const std::string& out_dir) {
  const Source src = ReadSynthetic(scan_dir);
  const Scan scan = ReadWalk(scan_dir, "scannet");
  const fs::path dir = fs::path(out_dir) / "scene0000_00";
  for (const char* sub : {"color", "pose", "intrinsic"}) fs::create_directories(dir / sub);
  fs::copy_file(scan.mesh_path, dir / "scene0000_00_vh_clean_2.ply",
                fs::copy_options::overwrite_existing);
  const PinholeIntrinsics& k = *scan.images.front().intrinsics;
  if (k.distortion.Any()) {
    Fail(scan.json_path,
         ": ScanNet's colour frames are undistorted; synth the walk without "
         "--walk-k1/--walk-k2");
  }
  // save_mat_to_file: a row per line. ScanNet's K puts pixel centres on integers: cx − ½.
  auto matrix = [](const fs::path& path, const Eigen::Matrix4d& m) {
    std::ofstream out(path);
    out << std::setprecision(17);
    for (int r = 0; r < 4; ++r)
      out << m(r, 0) << " " << m(r, 1) << " " << m(r, 2) << " " << m(r, 3) << "\n";
    if (!out) Fail(path.string(), ": write failed");
  };
  Eigen::Matrix4d kk = Eigen::Matrix4d::Identity();
  kk(0, 0) = k.fx, kk(1, 1) = k.fy, kk(0, 2) = k.cx - 0.5, kk(1, 2) = k.cy - 0.5;
  matrix(dir / "intrinsic" / "intrinsic_color.txt", kk);
  // Depth as SensorData.py's export_depth_images writes it (depth/<i>.png, 16-bit millimetres)
  // with export_intrinsics' other three matrices. The walk's depth is registered to its colour
  // camera, pixel for pixel: the same K, identity extrinsics (ScanNet's own depth camera is
  // 640 × 480 with a K of its own).
  WriteSens(scan, kk, dir / "scene0000_00.sens");
  const bool depth = fs::exists(DepthPathOf(scan.images.front().path));
  if (depth) {
    fs::create_directories(dir / "depth");
    matrix(dir / "intrinsic" / "intrinsic_depth.txt", kk);
    matrix(dir / "intrinsic" / "extrinsic_color.txt", Eigen::Matrix4d::Identity());
    matrix(dir / "intrinsic" / "extrinsic_depth.txt", Eigen::Matrix4d::Identity());
  }
  for (size_t i = 0; i < scan.images.size(); ++i) {
    const ScanCamera& cam = scan.images[i];
    if (cam.width != scan.images.front().width || cam.height != scan.images.front().height) {
      Fail(cam.path, ": ScanNet's frames share one size");
    }
    fs::copy_file(cam.path, dir / "color" / (std::to_string(i) + ".jpg"),
                  fs::copy_options::overwrite_existing);
    if (depth) {
      fs::copy_file(DepthPathOf(cam.path), dir / "depth" / (std::to_string(i) + ".png"),
                    fs::copy_options::overwrite_existing);
    }
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    t.block<3, 3>(0, 0) = cam.world_from_camera.rotation.toRotationMatrix();
    t.block<3, 1>(0, 3) = cam.world_from_camera.position;
    matrix(dir / "pose" / (std::to_string(i) + ".txt"), t);
  }
  // The annotation: one segment per object (its id; 0 for the rest), each vertex the segment of
  // an object face using it, one segGroup per object. Raw labels are ScanNet's words where they
  // differ from COCO's (sofa, table: mapped through the label table's nyu40class), COCO's
  // elsewhere.
  std::vector<int64_t> vertex_segment(src.mesh.NumVertices(), 0);
  for (size_t f = 0; f < src.face_object.size(); ++f) {
    if (!src.face_object[f]) continue;
    for (int k = 0; k < 3; ++k) vertex_segment[src.mesh.faces[3 * f + k]] = src.face_object[f];
  }
  WriteJson({{"params", {{"kThresh", "0.01"}, {"segMinVerts", "20"}}},
             {"sceneId", "scene0000_00"},
             {"segIndices", vertex_segment}},
            (dir / "scene0000_00_vh_clean_2.0.010000.segs.json").string());
  auto raw = [](const std::string& cls) {
    return cls == "couch" ? std::string("sofa") : cls == "dining table" ? "table" : cls;
  };
  Json groups = Json::array();
  std::set<std::string> labels;
  for (const TruthObject& o : src.objects) {
    groups.push_back(
        {{"id", o.id}, {"objectId", o.id}, {"segments", {o.id}}, {"label", raw(o.cls)}});
    labels.insert(raw(o.cls));
  }
  WriteJson({{"sceneId", "scannet.scene0000_00"},
             {"appId", "sg3d synth --layout scannet"},
             {"segGroups", groups},
             {"segmentsFile", "scannet.scene0000_00_vh_clean_2.0.010000.segs.json"}},
            (dir / "scene0000_00.aggregation.json").string());
  std::ofstream tsv(fs::path(out_dir) / "scannetv2-labels.combined.tsv");
  tsv << "id\traw_category\tcategory\tcount\tnyu40id\teigen13id\tnyuClass\tnyu40class\t"
         "eigen13class\tModelNet40\tModelNet10\tShapeNetCore55\tsynsetoffset\twnsynsetid\t"
         "wnsynsetkey\tmpcat40\tmpcat40index\n";
  int row = 1;
  for (const std::string& l : labels) {
    const std::string nyu = l == "sofa" ? "sofa" : l == "table" ? "table" : "otherprop";
    tsv << row++ << "\t" << l << "\t" << l << "\t1\t40\t13\t" << nyu << "\t" << nyu
        << "\t\t\t\t\t\t\t\t\t\n";
  }
  if (!tsv) Fail(out_dir, ": cannot write scannetv2-labels.combined.tsv");
  return {dir.string(), 0, src.objects.size(), 0};
}

LayoutResult WriteColmapLayout(const std::string& scan_dir, const std::string& out_dir) {
  const Scan scan = ReadWalk(scan_dir, "colmap");
  const fs::path dir = fs::path(out_dir) / "workspace";
  fs::create_directories(dir / "images");
  fs::create_directories(dir / "sparse");
  fs::copy_file(scan.mesh_path, dir / "meshed-poisson.ply", fs::copy_options::overwrite_existing);
  std::ofstream cameras_txt(dir / "sparse" / "cameras.txt"),
      images_txt(dir / "sparse" / "images.txt"), points_txt(dir / "sparse" / "points3D.txt");
  std::ofstream cameras_bin(dir / "sparse" / "cameras.bin", std::ios::binary),
      images_bin(dir / "sparse" / "images.bin", std::ios::binary),
      points_bin(dir / "sparse" / "points3D.bin", std::ios::binary);
  auto put = [](std::ofstream& out, const auto& v) {
    out.write(reinterpret_cast<const char*>(&v), sizeof v);  // little-endian, as COLMAP writes
  };
  cameras_txt << std::setprecision(17) << "# Camera list with one line of data per camera:\n"
              << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  images_txt << std::setprecision(17) << "# Image list with two lines of data per image:\n"
             << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
             << "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  points_txt << "# 3D point list (none: sg3d's layout writes poses only)\n";
  put(cameras_bin, static_cast<uint64_t>(scan.images.size()));  // a camera per image
  put(images_bin, static_cast<uint64_t>(scan.images.size()));
  put(points_bin, uint64_t{0});
  for (size_t i = 0; i < scan.images.size(); ++i) {
    const ScanCamera& cam = scan.images[i];
    const PinholeIntrinsics& k = *cam.intrinsics;
    const Distortion& d = k.distortion;
    const int32_t id = static_cast<int32_t>(i + 1);
    const double params[8] = {k.fx, k.fy, k.cx, k.cy, d.k1, d.k2, d.p1, d.p2};
    cameras_txt << id << " OPENCV " << cam.width << " " << cam.height;
    for (double p : params) cameras_txt << " " << p;
    cameras_txt << "\n";
    put(cameras_bin, id);
    put(cameras_bin, int32_t{4});  // OPENCV
    put(cameras_bin, static_cast<uint64_t>(cam.width));
    put(cameras_bin, static_cast<uint64_t>(cam.height));
    for (double p : params) put(cameras_bin, p);
    // world → camera: q = rotation⁻¹, t = −R(q) position.
    const Eigen::Quaterniond q = cam.world_from_camera.rotation.conjugate();
    const Eigen::Vector3d t = -(q * cam.world_from_camera.position);
    const std::string name = cam.name + fs::path(cam.path).extension().string();
    fs::copy_file(cam.path, dir / "images" / name, fs::copy_options::overwrite_existing);
    images_txt << id << " " << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << " " << t.x()
               << " " << t.y() << " " << t.z() << " " << id << " " << name << "\n\n";
    put(images_bin, id);
    for (double v : {q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z()}) put(images_bin, v);
    put(images_bin, id);
    images_bin.write(name.c_str(), static_cast<std::streamsize>(name.size() + 1));
    put(images_bin, uint64_t{0});  // no 2D points
  }
  for (std::ofstream* f :
       {&cameras_txt, &images_txt, &points_txt, &cameras_bin, &images_bin, &points_bin}) {
    f->close();
    if (!*f) Fail(dir.string(), ": writing the COLMAP model failed");
  }
  return {dir.string(), 0, 0, 0};
}

}  // namespace sg3d
