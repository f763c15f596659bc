// Gibson model folders (docs/DATASETS.md, "Gibson and the 3D Scene Graph"):
//   mesh.obj                 the mesh, y up; the 3D Scene Graph's face ids index its faces
//   camera_poses.csv         uuid, x, y, z, qx, qy, qz, qw per panorama (camera → world, in the
//                            mesh turned z up by +90° about x, as the official pipeline does)
//   pano/rgb/point_<uuid>_view_equirectangular_domain_rgb.png
// and the 3D Scene Graph annotation 3DSceneGraph_<model>.npz, read by the embedded helper.
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "scan/image_header.h"
#include "util/error.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

// Gibson's panorama frame: the centre column looks along camera +y, the top row along +z,
// x to the right (col = W/2 + W·atan2(x, y)/2π, row = H/2 − H·asin(z/|p|)/π). sg3d's camera
// frame is x right, y down, z forward; the columns of this matrix are sg3d's axes written in
// Gibson's camera frame, so a point s of sg3d's frame is M s = (s.x, s.z, −s.y) in Gibson's.
// Both put pixel centres at +½ (Gibson truncates the continuous column), so no pixel moves.
Eigen::Matrix3d GibsonCameraFromSg3d() {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return m;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out = SplitOn(line, ',');
  for (std::string& f : out) {
    if (!f.empty() && f.back() == '\r') f.pop_back();
    const size_t a = f.find_first_not_of(" \t"), b = f.find_last_not_of(" \t");
    f = a == std::string::npos ? "" : f.substr(a, b - a + 1);
  }
  return out;
}

double CsvNumber(const std::string& text, const std::string& where, const char* field) {
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size() ||
      !std::isfinite(v)) {
    Fail(where, ": ", field, " '", text, "' is not a finite number");
  }
  return v;
}

}  // namespace

// The official pipeline loads mesh.obj and applies Rx(+90°): (x, y, z) → (x, −z, y).
Eigen::Matrix3d GibsonWorldFromMesh() {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  return r;
}

Pose GibsonPoseToSg3d(const Eigen::Vector3d& position,
                      const Eigen::Quaterniond& world_from_gibson) {
  Pose p;
  p.position = position;
  p.rotation = Eigen::Quaterniond(world_from_gibson.toRotationMatrix() * GibsonCameraFromSg3d());
  return p;
}

Eigen::Quaterniond Sg3dPoseToGibson(const Pose& pose) {
  return Eigen::Quaterniond(pose.rotation.toRotationMatrix() * GibsonCameraFromSg3d().transpose());
}

std::string GibsonPanoramaFile(const std::string& uuid) {
  return "pano/rgb/point_" + uuid + "_view_equirectangular_domain_rgb.png";
}

Scan ReadGibson(const std::string& src, const SourceOptions& options) {
  if (!fs::is_directory(src)) Fail(src, ": not a Gibson model folder (no such directory)");
  const std::string model = fs::path(src).lexically_normal().filename().string().empty()
                                ? fs::path(src).lexically_normal().parent_path().filename().string()
                                : fs::path(src).lexically_normal().filename().string();
  Scan scan;
  scan.dir = src;
  scan.name = model;
  scan.mesh_file = "mesh.obj";
  scan.mesh_path = (fs::path(src) / "mesh.obj").string();
  scan.json_path = (fs::path(src) / "camera_poses.csv").string();
  if (!fs::exists(scan.mesh_path)) {
    Fail(scan.mesh_path,
         ": not found (a Gibson model folder holds mesh.obj, camera_poses.csv and pano/rgb/)");
  }
  scan.world_from_mesh = GibsonWorldFromMesh();

  std::ifstream in(scan.json_path);
  if (!in) {
    Fail(scan.json_path,
         ": not found (a Gibson model folder holds mesh.obj, camera_poses.csv and pano/rgb/)");
  }
  std::set<std::string> names;
  std::string line;
  size_t missing = 0;
  for (size_t number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = scan.json_path + ":" + std::to_string(number);
    const std::vector<std::string> f = SplitCsv(line);
    if (f.size() != 8) {
      Fail(where, ": expected 8 fields (uuid, x, y, z, qx, qy, qz, qw), got ", f.size());
    }
    static const char* kFields[] = {"uuid", "x", "y", "z", "qx", "qy", "qz", "qw"};
    double v[8];
    for (int k = 1; k < 8; ++k) v[k] = CsvNumber(f[k], where, kFields[k]);
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // the file's order is x, y, z, w
    if (std::abs(q.norm() - 1.0) > options.quaternion_tolerance) {
      Fail(where, ": quaternion (qx, qy, qz, qw) has norm ", q.norm(),
           ", expected a unit quaternion (tolerance ", options.quaternion_tolerance, ")");
    }
    ScanCamera cam;
    cam.name = f[0];
    if (!names.insert(cam.name).second) Fail(where, ": uuid '", cam.name, "' appears twice");
    cam.file = GibsonPanoramaFile(cam.name);
    cam.path = (fs::path(src) / cam.file).string();
    if (cam.name.empty() || !FileExists(cam.path)) {
      // Gibson folders list poses of panoramas they do not ship: say so, go on.
      ++missing;
      if (missing <= 5) scan.notes.push_back(where + ": no panorama " + cam.file + "; skipped");
      continue;
    }
    const ImageHeader h = ReadImageHeader(cam.path);
    cam.width = h.width;
    cam.height = h.height;
    cam.world_from_camera = GibsonPoseToSg3d({v[1], v[2], v[3]}, q.normalized());
    CheckCamera(cam, where);
    scan.panoramas.push_back(std::move(cam));
  }
  if (missing > 5) {
    scan.notes.push_back(std::to_string(missing) + " poses in " + scan.json_path +
                         " have no panorama in pano/rgb/; skipped");
  }
  if (scan.panoramas.empty()) {
    Fail(scan.json_path, ": no pose names a panorama in pano/rgb/ (expected ",
         GibsonPanoramaFile("<uuid>"), ")");
  }

  // The 3D Scene Graph annotation: given, or next to the model's files.
  std::string npz = options.annotations;
  if (npz.empty()) {
    const fs::path guess = fs::path(src) / ("3DSceneGraph_" + model + ".npz");
    if (fs::exists(guess)) npz = guess.string();
  }
  if (!npz.empty()) {
    if (!fs::exists(npz)) Fail(npz, ": annotation file not found");
    SG3D_CHECK(!options.work_dir.empty(), "the Gibson reader needs a work folder");
    const fs::path out = fs::path(options.work_dir) / "gibson_annotation";
    fs::create_directories(out);
    RunNpzHelper({"read", npz, out.string()}, npz);
    scan.truth_objects_file = (out / "objects.txt").string();
    scan.truth_rooms_file = (out / "rooms.txt").string();
    scan.notes.push_back("3D Scene Graph annotation " + npz + " read as ground truth");
  }
  return scan;
}

}  // namespace sg3d
