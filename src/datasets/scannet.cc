// ScanNet scans (docs/DATASETS.md, "ScanNet"): a scan's folder with its mesh and the frames
// ScanNet's own SensReader (SensReader/python/SensorData.py) exports from the .sens file:
//
//   SRC/<scene>_vh_clean_2.ply        the mesh (ScanNet's world frame, z up)
//   SRC/color/<i>.jpg                 colour frames (1296 × 968), i the frame index
//   SRC/pose/<i>.txt                  camera → world, 4 × 4, OpenCV camera axes; a frame whose
//                                     tracking failed has -inf / nan in it and is skipped
//   SRC/intrinsic/intrinsic_color.txt the colour camera's 4 × 4 K (fx, fy, cx, cy; pixel
//                                     centres on integers, as OpenCV's: ½ is added to cx, cy)
//
// (export_color_images, export_poses and export_intrinsics write exactly these; save_mat_to_file
// writes each row of a matrix on a line, numbers separated by spaces.) Frames are named
// frame_<i> with i zero-padded to 5 digits (frame_00042), in index order. ScanNet's colour frames
// come undistorted: no lens terms.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "scan/image_header.h"
#include "util/error.h"
#include "util/limits.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

// A 4 × 4 matrix as save_mat_to_file writes it; `finite` false when any entry is inf or nan
// (SensReader writes -inf for a lost frame). Fails naming the file for anything else.
Eigen::Matrix4d ReadMatrix(const std::string& path, bool* finite) {
  std::ifstream in(path);
  if (!in) Fail(path, ": cannot open");
  Eigen::Matrix4d m;
  *finite = true;
  for (int r = 0; r < 4; ++r) {
    std::string line;
    if (!std::getline(in, line)) Fail(path, ": expected 4 rows of 4 numbers, got ", r, " rows");
    std::istringstream s(line);
    for (int c = 0; c < 4; ++c) {
      std::string word;
      if (!(s >> word)) Fail(path, ":", r + 1, ": expected 4 numbers");
      try {
        size_t used = 0;
        m(r, c) = std::stod(word, &used);
        if (used != word.size()) throw std::invalid_argument("trailing");
      } catch (const std::out_of_range&) {
        m(r, c) = std::nan("");
      } catch (const std::exception&) {
        Fail(path, ":", r + 1, ": '", word, "' is not a number");
      }
      *finite = *finite && std::isfinite(m(r, c));
    }
  }
  return m;
}

}  // namespace

Scan ReadScannet(const std::string& src, const SourceOptions& options) {
  Scan scan;
  scan.dir = src;
  scan.format = "scannet";
  const std::string scene = fs::path(src).filename().string();
  scan.name = options.building.empty() ? scene : options.building;
  scan.mesh_file = scene + "_vh_clean_2.ply";
  scan.mesh_path = (fs::path(src) / scan.mesh_file).string();
  if (!fs::exists(scan.mesh_path)) {
    Fail(src, ": no ", scan.mesh_file,
         " (a ScanNet scan's folder is named by its scene and holds "
         "its mesh and the SensReader export: color/, pose/, intrinsic/)");
  }
  const std::string k_path = (fs::path(src) / "intrinsic" / "intrinsic_color.txt").string();
  scan.json_path = k_path;  // what the building's checksum covers
  bool finite = true;
  const Eigen::Matrix4d k = ReadMatrix(k_path, &finite);
  if (!finite || !(k(0, 0) > 0) || !(k(1, 1) > 0)) {
    Fail(k_path, ": expected a colour camera matrix with fx, fy > 0");
  }
  // The frames: color/<i>.jpg with pose/<i>.txt, by index.
  std::map<long, fs::path> colour;
  const fs::path colour_dir = fs::path(src) / "color";
  if (!fs::is_directory(colour_dir))
    Fail(colour_dir.string(), ": not found (SensReader's --export_color_images)");
  for (const auto& e : fs::directory_iterator(colour_dir)) {
    if (e.path().extension() != ".jpg") continue;
    const std::string stem = e.path().stem().string();
    if (stem.empty() || stem.size() > 9 ||
        stem.find_first_not_of("0123456789") != std::string::npos) {
      continue;  // not a frame SensReader wrote
    }
    colour[std::stol(stem)] = e.path();
  }
  if (colour.empty()) Fail(colour_dir.string(), ": no frames (<index>.jpg)");
  size_t lost = 0, unposed = 0;
  for (const auto& [index, path] : colour) {
    const std::string pose_path =
        (fs::path(src) / "pose" / (std::to_string(index) + ".txt")).string();
    if (!FileExists(pose_path)) {
      ++unposed;
      continue;
    }
    const Eigen::Matrix4d t = ReadMatrix(pose_path, &finite);
    if (!finite) {
      ++lost;
      continue;
    }
    const Eigen::Matrix3d r = t.block<3, 3>(0, 0);
    if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > options.quaternion_tolerance ||
        r.determinant() < 0) {
      Fail(pose_path, ": the rotation block is not a rotation (orthonormal, determinant 1)");
    }
    ScanCamera cam;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05ld", index);
    cam.name = name;
    cam.file = "color/" + path.filename().string();
    cam.path = path.string();
    const ImageHeader h = ReadImageHeader(cam.path);
    cam.width = h.width;
    cam.height = h.height;
    cam.intrinsics = PinholeIntrinsics{k(0, 0), k(1, 1), k(0, 2) + 0.5, k(1, 2) + 0.5, {}};
    cam.world_from_camera.rotation = Eigen::Quaterniond(r).normalized();
    cam.world_from_camera.position = t.block<3, 1>(0, 3);
    CheckCamera(cam, pose_path);
    scan.images.push_back(std::move(cam));
  }
  if (lost) {
    scan.notes.push_back(std::to_string(lost) + " frames of " + scene +
                         " have no pose (tracking lost: -inf in pose/<i>.txt); skipped");
  }
  if (unposed) scan.notes.push_back(std::to_string(unposed) + " frames have no pose file; skipped");
  if (scan.images.empty()) Fail(src, ": no frame has a valid pose");
  return scan;
}

}  // namespace sg3d
