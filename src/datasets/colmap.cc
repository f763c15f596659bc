// COLMAP reconstructions (docs/DATASETS.md, "COLMAP"): a dense workspace as COLMAP's
// image_undistorter and poisson_mesher leave it, read field for field as COLMAP's own
// scripts/python/read_write_model.py reads it.
//
//   SRC/sparse/ (or SRC/sparse/0/): cameras.bin and images.bin (COLMAP's default), else
//                cameras.txt and images.txt
//   SRC/images/NAME: the images, NAME as images.{bin,txt} has it
//   SRC/meshed-poisson.ply, meshed-delaunay.ply or mesh.ply: the mesh, in the model's world
//                frame, which sg3d takes to be z up (orient the model first, e.g. with
//                model_orientation_aligner)
//
// Camera models: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, and FULL_OPENCV
// whose rational terms k4 k5 k6 are 0; fisheye models are refused. Principal points are
// COLMAP's, whose upper-left pixel centre is (0.5, 0.5): sg3d's convention. An image's pose
// is world → camera (q, t) with OpenCV's camera axes: world_from_camera = (q⁻¹, −R(q)ᵀ t).
// Cameras are named by the image's NAME without its extension, '/' made '_'.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "util/error.h"
#include "util/limits.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

struct ColmapCamera {
  std::string model;
  int width = 0, height = 0;
  PinholeIntrinsics k;
};

// Parameters per model (COLMAP's src/colmap/sensor/models.h), and their meaning.
int ParamCount(const std::string& model) {
  static const std::map<std::string, int> counts = {{"SIMPLE_PINHOLE", 3},
                                                    {"PINHOLE", 4},
                                                    {"SIMPLE_RADIAL", 4},
                                                    {"RADIAL", 5},
                                                    {"OPENCV", 8},
                                                    {"OPENCV_FISHEYE", 8},
                                                    {"FULL_OPENCV", 12},
                                                    {"FOV", 5},
                                                    {"SIMPLE_RADIAL_FISHEYE", 4},
                                                    {"RADIAL_FISHEYE", 5},
                                                    {"THIN_PRISM_FISHEYE", 12}};
  const auto it = counts.find(model);
  return it == counts.end() ? -1 : it->second;
}

const char* ModelName(int id) {
  static const char* names[] = {"SIMPLE_PINHOLE",
                                "PINHOLE",
                                "SIMPLE_RADIAL",
                                "RADIAL",
                                "OPENCV",
                                "OPENCV_FISHEYE",
                                "FULL_OPENCV",
                                "FOV",
                                "SIMPLE_RADIAL_FISHEYE",
                                "RADIAL_FISHEYE",
                                "THIN_PRISM_FISHEYE"};
  return id >= 0 && id < 11 ? names[id] : nullptr;
}

PinholeIntrinsics Intrinsics(const std::string& model, const std::vector<double>& p,
                             const std::string& where) {
  PinholeIntrinsics k;
  Distortion& d = k.distortion;
  if (model == "SIMPLE_PINHOLE" || model == "SIMPLE_RADIAL" || model == "RADIAL") {
    k.fx = k.fy = p[0];
    k.cx = p[1];
    k.cy = p[2];
    if (model != "SIMPLE_PINHOLE") d.k1 = p[3];
    if (model == "RADIAL") d.k2 = p[4];
  } else if (model == "PINHOLE" || model == "OPENCV" || model == "FULL_OPENCV") {
    k.fx = p[0], k.fy = p[1], k.cx = p[2], k.cy = p[3];
    if (model != "PINHOLE") d.k1 = p[4], d.k2 = p[5], d.p1 = p[6], d.p2 = p[7];
    if (model == "FULL_OPENCV") {
      d.k3 = p[8];
      if (p[9] != 0 || p[10] != 0 || p[11] != 0) {
        Fail(where, ": FULL_OPENCV with rational terms k4 k5 k6 is not read (only k1 k2 p1 p2 k3)");
      }
    }
  } else {
    Fail(where, ": camera model ", model,
         " is not read (expected SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV or "
         "FULL_OPENCV: undistort fisheye images with COLMAP's image_undistorter first)");
  }
  for (double v : p) {
    if (!std::isfinite(v)) Fail(where, ": camera parameters must be finite");
  }
  return k;
}

Pose PoseOf(const double q[4], const double t[3], double tolerance, const std::string& where) {
  Eigen::Quaterniond camera_from_world(q[0], q[1], q[2], q[3]);
  if (!camera_from_world.coeffs().allFinite() || !std::isfinite(t[0]) || !std::isfinite(t[1]) ||
      !std::isfinite(t[2]) || std::abs(camera_from_world.norm() - 1) > tolerance) {
    Fail(where, ": QW QX QY QZ must be a unit quaternion and TX TY TZ finite");
  }
  camera_from_world.normalize();
  Pose p;
  p.rotation = camera_from_world.conjugate();
  p.position = -(p.rotation * Eigen::Vector3d(t[0], t[1], t[2]));
  return p;
}

// cameras.txt: "CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]" per line, '#' comments.
std::map<int64_t, ColmapCamera> ReadCamerasText(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail(path, ": cannot open");
  std::map<int64_t, ColmapCamera> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) {
      continue;
    }
    const std::string where = path + ":" + std::to_string(n);
    std::istringstream s(line);
    int64_t id = 0;
    int64_t w = 0, h = 0;
    ColmapCamera c;
    if (!(s >> id >> c.model >> w >> h))
      Fail(where, ": expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS");
    const int count = ParamCount(c.model);
    if (count < 0) Fail(where, ": unknown camera model '", c.model, "'");
    std::vector<double> p(count);
    for (double& v : p) {
      if (!(s >> v)) Fail(where, ": ", c.model, " needs ", count, " parameters");
    }
    if (w < 1 || h < 1 || w > limits::kMaxImageSide || h > limits::kMaxImageSide) {
      Fail(where, ": WIDTH and HEIGHT must be 1 to ", limits::kMaxImageSide);
    }
    c.width = static_cast<int>(w), c.height = static_cast<int>(h);
    c.k = Intrinsics(c.model, p, where);
    if (!out.emplace(id, c).second) Fail(where, ": camera ", id, " is given twice");
  }
  return out;
}

struct ColmapImage {
  int64_t camera_id = 0;
  std::string name;
  Pose pose;
  std::string where;
};

// images.txt: "IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME", then the image's 2D points on
// the next line (read and ignored, as read_write_model.py does, even when empty).
std::vector<ColmapImage> ReadImagesText(const std::string& path, double tolerance) {
  std::ifstream in(path);
  if (!in) Fail(path, ": cannot open");
  std::vector<ColmapImage> out;
  std::string line, points;
  for (int n = 1; std::getline(in, line); ++n) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    ColmapImage im;
    im.where = path + ":" + std::to_string(n);
    std::istringstream s(line);
    int64_t id = 0;
    double q[4], t[3];
    if (!(s >> id >> q[0] >> q[1] >> q[2] >> q[3] >> t[0] >> t[1] >> t[2] >> im.camera_id >>
          im.name)) {
      Fail(im.where, ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    }
    im.pose = PoseOf(q, t, tolerance, im.where);
    out.push_back(std::move(im));
    std::getline(in, points);
    ++n;
  }
  return out;
}

// Little-endian reads of a binary model, bounded by the file's size.
class BinaryFile {
 public:
  explicit BinaryFile(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) Fail(path, ": cannot open");
    size_ = fs::file_size(path);
  }
  template <typename T>
  T Read(const char* what) {
    T v;
    Need(sizeof v, what);
    in_.read(reinterpret_cast<char*>(&v), sizeof v);
    offset_ += sizeof v;
    return v;
  }
  void Skip(uint64_t bytes, const char* what) {
    Need(bytes, what);
    in_.seekg(static_cast<std::streamoff>(bytes), std::ios::cur);
    offset_ += bytes;
  }
  // A count of records of at least `record` bytes each: no more than the rest of the file holds.
  uint64_t Count(uint64_t record, const char* what) {
    const uint64_t n = Read<uint64_t>(what);
    if (record > 0 && n > (size_ - offset_) / record) {
      Fail(path_, ": ", what, " says ", n, " but the file holds at most ",
           (size_ - offset_) / record);
    }
    return n;
  }
  std::string Name(const char* what) {
    std::string s;
    for (;;) {
      const char c = Read<char>(what);
      if (c == '\0') return s;
      if (s.size() >= 4096) Fail(path_, ": ", what, ": longer than 4096 bytes");
      s += c;
    }
  }

 private:
  void Need(uint64_t bytes, const char* what) const {
    if (bytes > size_ - offset_) Fail(path_, ": ends inside ", what, " (byte ", offset_, ")");
  }
  std::string path_;
  std::ifstream in_;
  uint64_t size_ = 0, offset_ = 0;
};

std::map<int64_t, ColmapCamera> ReadCamerasBinary(const std::string& path) {
  BinaryFile f(path);
  std::map<int64_t, ColmapCamera> out;
  const uint64_t n = f.Count(24, "the number of cameras");
  for (uint64_t i = 0; i < n; ++i) {
    const std::string where = path + ": camera " + std::to_string(i);
    const int32_t id = f.Read<int32_t>("a camera id");
    const int32_t model_id = f.Read<int32_t>("a camera model id");
    const uint64_t w = f.Read<uint64_t>("a width"), h = f.Read<uint64_t>("a height");
    const char* model = ModelName(model_id);
    if (!model) Fail(where, ": unknown camera model id ", model_id);
    std::vector<double> p(ParamCount(model));
    for (double& v : p) v = f.Read<double>("camera parameters");
    if (w < 1 || h < 1 || w > static_cast<uint64_t>(limits::kMaxImageSide) ||
        h > static_cast<uint64_t>(limits::kMaxImageSide)) {
      Fail(where, ": width and height must be 1 to ", limits::kMaxImageSide);
    }
    ColmapCamera c;
    c.model = model;
    c.width = static_cast<int>(w), c.height = static_cast<int>(h);
    c.k = Intrinsics(c.model, p, where);
    if (!out.emplace(id, c).second) Fail(where, ": camera ", id, " is given twice");
  }
  return out;
}

std::vector<ColmapImage> ReadImagesBinary(const std::string& path, double tolerance) {
  BinaryFile f(path);
  std::vector<ColmapImage> out;
  const uint64_t n = f.Count(64 + 1 + 8, "the number of images");
  for (uint64_t i = 0; i < n; ++i) {
    ColmapImage im;
    im.where = path + ": image " + std::to_string(i);
    f.Read<int32_t>("an image id");
    double q[4], t[3];
    for (double& v : q) v = f.Read<double>("a rotation");
    for (double& v : t) v = f.Read<double>("a translation");
    im.camera_id = f.Read<int32_t>("a camera id");
    im.name = f.Name("an image name");
    const uint64_t points = f.Count(24, "the number of 2D points");
    f.Skip(24 * points, "2D points");
    im.pose = PoseOf(q, t, tolerance, im.where);
    out.push_back(std::move(im));
  }
  return out;
}

}  // namespace

Scan ReadColmap(const std::string& src, const SourceOptions& options) {
  Scan scan;
  scan.dir = src;
  scan.format = "colmap";
  fs::path sparse = fs::path(src) / "sparse";
  if (!fs::exists(sparse / "cameras.bin") && !fs::exists(sparse / "cameras.txt") &&
      fs::exists(sparse / "0")) {
    sparse /= "0";
  }
  const bool binary = fs::exists(sparse / "cameras.bin") && fs::exists(sparse / "images.bin");
  const std::string cameras_file = (sparse / (binary ? "cameras.bin" : "cameras.txt")).string();
  const std::string images_file = (sparse / (binary ? "images.bin" : "images.txt")).string();
  if (!fs::exists(cameras_file) || !fs::exists(images_file)) {
    Fail(src, ": no COLMAP model (expected sparse/cameras.bin and images.bin, or .txt, under ", src,
         "/sparse or sparse/0)");
  }
  scan.json_path = images_file;  // what the building's checksum covers
  const auto cameras = binary ? ReadCamerasBinary(cameras_file) : ReadCamerasText(cameras_file);
  const auto images = binary ? ReadImagesBinary(images_file, options.quaternion_tolerance)
                             : ReadImagesText(images_file, options.quaternion_tolerance);
  if (images.empty()) Fail(images_file, ": the model has no images");
  for (const char* name : {"meshed-poisson.ply", "meshed-delaunay.ply", "mesh.ply"}) {
    if (fs::exists(fs::path(src) / name)) {
      scan.mesh_file = name;
      break;
    }
  }
  if (scan.mesh_file.empty()) {
    Fail(src,
         ": no mesh (expected meshed-poisson.ply, meshed-delaunay.ply or mesh.ply in the "
         "model's world frame)");
  }
  scan.mesh_path = (fs::path(src) / scan.mesh_file).string();
  scan.name = options.building.empty() ? fs::path(src).filename().string() : options.building;
  std::set<std::string> names;
  for (const ColmapImage& im : images) {
    const auto c = cameras.find(im.camera_id);
    if (c == cameras.end())
      Fail(im.where, ": CAMERA_ID ", im.camera_id, " is not in ", cameras_file);
    // A NAME is a path under SRC/images: none climbs out of it.
    const fs::path name(im.name);
    bool climbs = name.is_absolute();
    for (const fs::path& part : name) climbs = climbs || part == "..";
    if (climbs) Fail(im.where, ": NAME '", im.name, "' is not a path inside ", src, "/images");
    ScanCamera cam;
    cam.file = "images/" + im.name;
    cam.path = (fs::path(src) / cam.file).string();
    if (!FileExists(cam.path)) Fail(im.where, ": image '", cam.path, "' not found");
    std::string stem = fs::path(im.name).replace_extension().string();
    for (char& ch : stem) {
      if (ch == '/' || ch == '\\') ch = '_';
    }
    cam.name = stem;
    if (!names.insert(cam.name).second) {
      Fail(im.where, ": another image is named '", cam.name, "' too");
    }
    cam.width = c->second.width;
    cam.height = c->second.height;
    cam.intrinsics = c->second.k;
    cam.world_from_camera = im.pose;
    CheckCamera(cam, im.where);
    scan.images.push_back(std::move(cam));
  }
  return scan;
}

}  // namespace sg3d
