// The native scan layout (docs/SCAN_FORMAT.md): a folder with scan.json naming the mesh, the
// panoramas with their poses, optional pinhole images and optional ground truth.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/mesh.h"

namespace sg3d {

struct PinholeIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels, continuous coordinates (camera.h)
  Distortion distortion;                  // OpenCV's k1 k2 p1 p2 k3; zero: none
  PinholeModel Model(int width, int height) const {
    return PinholeModel(width, height, fx, fy, cx, cy, distortion);
  }
};

struct ScanCamera {
  std::string name;
  std::string file;  // as written in scan.json, relative to the scan folder
  std::string path;  // resolved path
  int width = 0, height = 0;
  std::optional<PinholeIntrinsics> intrinsics;  // set for pinhole images, empty for panoramas
  Pose world_from_camera;
  // A posed RGB-D frame's depth image, resolved; empty: none. 16-bit PNG, millimetres along the
  // camera's z, 0 where the sensor has none. Stored in camera.depth_path; the project stage
  // refines the frame's pose by it and `sg3d check` compares it with the mesh.
  std::string depth_path;
};

// The depth image beside a pinhole image `path` (frames/frame_00000.jpg →
// frames/frame_00000.depth.png), pixel for pixel the colour image's: what `sg3d synth --walk`
// writes, and where a native scan's pinhole image without a "depth" field has its depth.
std::string DepthPathOf(const std::string& path);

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

  // Set by the readers of datasets' own layouts (datasets/datasets.h, docs/DATASETS.md):
  std::string format = "native";  // which reader made this scan
  // The world frame (z up) from the mesh file's frame: Gibson's mesh.obj is y up. A signed
  // permutation of the axes, applied exactly (ReadScanMesh), so face ids and coordinates
  // survive a round trip bit for bit.
  Eigen::Matrix3d world_from_mesh = Eigen::Matrix3d::Identity();
  // The annotations a dataset ships, as per-face label files (ground truth for `sg3d truth`;
  // a build never reads them): objects (name, tab, COCO class) and rooms (name, tab, scene
  // category), the formats of docs/SCAN_FORMAT.md.
  std::optional<std::string> truth_objects_file, truth_rooms_file;
  // The classes the annotation can hold (2D-3D-S: chair, couch, dining table); empty: all of
  // COCO. Eval scores a build only on these against such a truth.
  std::vector<std::string> truth_classes;
  std::vector<std::string> notes;  // what the reader found worth saying (printed by ingest)
};

struct ScanReadOptions {
  double quaternion_tolerance = 1e-3;  // | |q| − 1 | above this is refused
};

// Parses and checks scan.json: types of every field, unit quaternions, unique camera names,
// referenced files exist. Throws sg3d::Error naming the file and the field.
Scan ReadScan(const std::string& dir, const ScanReadOptions& options = {});

// The checks scan.json's cameras get (name, image size limits, 2:1 panoramas, pinhole
// intrinsics, position limits), for cameras a dataset reader made; `where` names the file
// (and line) they came from.
void CheckCamera(const ScanCamera& cam, const std::string& where);

// The scan's mesh in the world frame: the file read (PLY or OBJ) and `world_from_mesh`
// applied.
Mesh ReadScanMesh(const Scan& scan);

// Writes scan.json for `scan` (paths relative to scan.dir are taken from the `file` fields).
void WriteScan(const Scan& scan);

}  // namespace sg3d
