// The native scan layout (docs/SCAN_FORMAT.md): a folder with scan.json naming the mesh, the
// panoramas with their poses, optional pinhole images and optional ground truth.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"

namespace sg3d {

struct PinholeIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels, continuous coordinates (camera.h)
};

struct ScanCamera {
  std::string name;
  std::string file;  // as written in scan.json, relative to the scan folder
  std::string path;  // resolved path
  int width = 0, height = 0;
  std::optional<PinholeIntrinsics> intrinsics;  // set for pinhole images, empty for panoramas
  Pose world_from_camera;
};

struct Scan {
  std::string dir;        // the scan folder
  std::string json_path;  // dir/scan.json
  std::string name;
  std::string mesh_file;  // as written
  std::string mesh_path;  // resolved
  std::vector<ScanCamera> panoramas;
  std::vector<ScanCamera> images;
  std::optional<std::string> ground_truth_db;  // resolved path
  std::optional<std::string> ground_truth_distractors;
  std::optional<std::string> rooms_file;  // per-face room labels
};

struct ScanReadOptions {
  double quaternion_tolerance = 1e-3;  // | |q| − 1 | above this is refused
};

// Parses and checks scan.json: types of every field, unit quaternions, unique camera names,
// referenced files exist. Throws sg3d::Error naming the file and the field.
Scan ReadScan(const std::string& dir, const ScanReadOptions& options = {});

// Writes scan.json for `scan` (paths relative to scan.dir are taken from the `file` fields).
void WriteScan(const Scan& scan);

}  // namespace sg3d
