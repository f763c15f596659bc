// nerfstudio captures (docs/DATASETS.md, "nerfstudio"): SRC/transforms.json, the file that
// nerfstudio's `ns-process-data` and the phone-capture apps (Polycam, Record3D, Scaniverse)
// write, read field for field as nerfstudio's own data parser reads it
// (nerfstudio/data/dataparsers/nerfstudio_dataparser.py), plus the mesh beside it.
//
//   intrinsics: fl_x, fl_y, cx, cy, w, h at the top, or per frame where the top lacks them;
//               k1, k2, k3, p1, p2 likewise (OpenCV's lens; k4, the fisheye term, must be 0);
//               cx, cy in continuous pixels, as sg3d's (nerfstudio casts pixel centres + ½)
//   camera_model: absent or a perspective model (PINHOLE, SIMPLE_PINHOLE, SIMPLE_RADIAL,
//               RADIAL, OPENCV), or EQUIRECTANGULAR (the frames are panoramas, w = 2h);
//               OPENCV_FISHEYE and others are refused
//   frames[].file_path: the image, relative to SRC; frames[].depth_file_path: its depth image
//               (optional; 16-bit millimetres); frames[].transform_matrix: 4 × 4
//               camera-to-world with nerfstudio's (OpenGL's) camera axes, x right, y up,
//               z backwards: sg3d's camera (x right, y down, z forward) is it with y and z
//               negated
//   the mesh:   SRC/mesh.ply, SRC/mesh.obj or SRC/poisson_mesh.ply (`ns-export poisson`), in
//               the frames' world frame, z up
//
// Cameras are named by their image's file stem. No annotations: a build's truth comes from
// `--oracle-truth` or nowhere.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "util/error.h"
#include "util/json_fields.h"
#include "util/limits.h"

namespace sg3d {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using json_fields::Ctx;

namespace {

// The meshes looked for beside transforms.json, in this order.
const char* const kMeshNames[] = {"mesh.ply", "mesh.obj", "poisson_mesh.ply"};

// A frame's field, else the file's (nerfstudio's "fixed" intrinsics), else `fallback` or a
// failure naming both places.
double Intrinsic(const Json& frame, const Json& top, const char* key, const Ctx& frame_ctx,
                 const Ctx& top_ctx, std::optional<double> fallback = std::nullopt) {
  if (top.contains(key)) return json_fields::Number(top[key], top_ctx.Key(key));
  if (frame.contains(key)) return json_fields::Number(frame[key], frame_ctx.Key(key));
  if (fallback) return *fallback;
  frame_ctx.Key(key).FailMessage("required field is missing (and the file has no top-level " +
                                 std::string(key) + ")");
}

Pose PoseOf(const Json& m, const Ctx& ctx, double tolerance) {
  const Json& rows = json_fields::Array(m, ctx);
  if (rows.size() != 4 && rows.size() != 3) ctx.FailMessage("expected 4 rows of 4 numbers");
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (size_t r = 0; r < rows.size(); ++r) {
    const auto row = json_fields::Numbers<4>(rows[r], ctx.Index(r));
    for (int c = 0; c < 4; ++c) t(static_cast<int>(r), c) = row[c];
  }
  if (rows.size() == 4 && (t.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    ctx.FailMessage("the last row must be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d r_gl = t.block<3, 3>(0, 0);
  if ((r_gl.transpose() * r_gl - Eigen::Matrix3d::Identity()).norm() > tolerance ||
      r_gl.determinant() < 0) {
    ctx.FailMessage("the rotation block is not a rotation (orthonormal, determinant 1) to " +
                    std::to_string(tolerance) + "; nerfstudio's scale goes in the positions");
  }
  const Pose p = NerfstudioPoseToSg3d(t);
  if (!p.position.allFinite() || p.position.cwiseAbs().maxCoeff() > limits::kMaxCoordinate) {
    ctx.FailMessage("the position is outside the coordinate limit of ±1e6 m");
  }
  return p;
}

}  // namespace

Scan ReadNerfstudio(const std::string& src, const SourceOptions& options) {
  Scan scan;
  scan.dir = src;
  scan.json_path = (fs::path(src) / "transforms.json").string();
  scan.format = "nerfstudio";
  std::ifstream in(scan.json_path);
  if (!in) Fail(scan.json_path, ": cannot open (a nerfstudio capture folder has transforms.json)");
  Json root;
  try {
    root = Json::parse(in, json_fields::DepthLimit(scan.json_path));
  } catch (const Json::exception& e) {
    Fail(scan.json_path, ": not valid JSON: ", e.what());
  }
  const Ctx top{scan.json_path, ""};
  json_fields::Object(root, top);
  scan.name = options.building.empty() ? fs::path(src).filename().string() : options.building;
  if (scan.name.empty()) scan.name = "nerfstudio capture";

  std::string model = "OPENCV";
  if (root.contains("camera_model")) {
    model = json_fields::String(root["camera_model"], top.Key("camera_model"));
  }
  static const std::set<std::string> perspective = {"PINHOLE", "SIMPLE_PINHOLE", "SIMPLE_RADIAL",
                                                    "RADIAL",  "OPENCV",         "PERSPECTIVE"};
  const bool panoramas = model == "EQUIRECTANGULAR";
  if (!panoramas && !perspective.count(model)) {
    top.Key("camera_model")
        .FailMessage("'" + model +
                     "' is not read (expected a perspective model such as OPENCV or PINHOLE, or "
                     "EQUIRECTANGULAR)");
  }

  for (const char* name : kMeshNames) {
    if (fs::exists(fs::path(src) / name)) {
      scan.mesh_file = name;
      break;
    }
  }
  if (scan.mesh_file.empty()) {
    Fail(src,
         ": no mesh beside transforms.json (expected mesh.ply, mesh.obj or poisson_mesh.ply "
         "in the frames' world frame)");
  }
  scan.mesh_path = (fs::path(src) / scan.mesh_file).string();

  const Ctx frames_ctx = top.Key("frames");
  const Json& frames = json_fields::Array(json_fields::Required(root, top, "frames"), frames_ctx);
  if (frames.empty()) frames_ctx.FailMessage("expected at least one frame");
  std::set<std::string> names;
  for (size_t i = 0; i < frames.size(); ++i) {
    const Ctx fc = frames_ctx.Index(i);
    const Json& f = json_fields::Object(frames[i], fc);
    ScanCamera cam;
    cam.file = json_fields::String(json_fields::Required(f, fc, "file_path"), fc.Key("file_path"));
    if (cam.file.empty()) fc.Key("file_path").FailMessage("expected a file name");
    const fs::path path =
        fs::path(cam.file).is_absolute() ? fs::path(cam.file) : fs::path(src) / cam.file;
    // FileExists, not fs::exists: a name the system cannot look up (too long) is not found,
    // where fs::exists throws.
    if (!FileExists(path.string()))
      fc.Key("file_path").FailMessage("file '" + path.string() + "' not found");
    cam.path = path.string();
    // Its depth image (RGB-D captures: Record3D, Polycam, ns-process-data), as the dataparser
    // reads frames[].depth_file_path: relative to SRC, 16-bit, millimetres (its default
    // depth_unit_scale_factor 1e-3), of the image's size or scaled to it.
    if (f.contains("depth_file_path")) {
      const Ctx dc = fc.Key("depth_file_path");
      const std::string file = json_fields::String(f.at("depth_file_path"), dc);
      if (file.empty()) dc.FailMessage("expected a file name");
      const fs::path depth = fs::path(file).is_absolute() ? fs::path(file) : fs::path(src) / file;
      if (!FileExists(depth.string())) dc.FailMessage("file '" + depth.string() + "' not found");
      cam.depth_path = depth.string();
    }
    cam.name = fs::path(cam.file).stem().string();
    if (!names.insert(cam.name).second) {
      fc.Key("file_path")
          .FailMessage("another frame's image has the stem '" + cam.name +
                       "' too (cameras are named by their image's stem)");
    }
    const double w = Intrinsic(f, root, "w", fc, top), h = Intrinsic(f, root, "h", fc, top);
    if (w != std::floor(w) || h != std::floor(h) || w < 1 || h < 1 || w > limits::kMaxImageSide ||
        h > limits::kMaxImageSide) {
      fc.Key("w").FailMessage("w and h must be whole pixel counts of 1 to " +
                              std::to_string(limits::kMaxImageSide));
    }
    cam.width = static_cast<int>(w);
    cam.height = static_cast<int>(h);
    if (!panoramas) {
      PinholeIntrinsics k;
      k.fx = Intrinsic(f, root, "fl_x", fc, top);
      k.fy = Intrinsic(f, root, "fl_y", fc, top);
      k.cx = Intrinsic(f, root, "cx", fc, top);
      k.cy = Intrinsic(f, root, "cy", fc, top);
      k.distortion.k1 = Intrinsic(f, root, "k1", fc, top, 0.0);
      k.distortion.k2 = Intrinsic(f, root, "k2", fc, top, 0.0);
      k.distortion.k3 = Intrinsic(f, root, "k3", fc, top, 0.0);
      k.distortion.p1 = Intrinsic(f, root, "p1", fc, top, 0.0);
      k.distortion.p2 = Intrinsic(f, root, "p2", fc, top, 0.0);
      if (Intrinsic(f, root, "k4", fc, top, 0.0) != 0) {
        fc.Key("k4").FailMessage("a fisheye term; sg3d reads OpenCV's perspective lens only");
      }
      cam.intrinsics = k;
    }
    cam.world_from_camera = PoseOf(json_fields::Required(f, fc, "transform_matrix"),
                                   fc.Key("transform_matrix"), options.quaternion_tolerance);
    CheckCamera(cam, scan.json_path + ": frames[" + std::to_string(i) + "]");
    (panoramas ? scan.panoramas : scan.images).push_back(std::move(cam));
  }
  return scan;
}

// sg3d's camera axes in nerfstudio's: x kept, y and z negated (an involution: the same matrix
// takes nerfstudio's to sg3d's).
Pose NerfstudioPoseToSg3d(const Eigen::Matrix4d& t) {
  Pose p;
  p.rotation = Eigen::Quaterniond(t.block<3, 3>(0, 0) * Eigen::Vector3d(1, -1, -1).asDiagonal())
                   .normalized();
  p.position = t.block<3, 1>(0, 3);
  return p;
}

Eigen::Matrix4d Sg3dPoseToNerfstudio(const Pose& pose) {
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t.block<3, 3>(0, 0) = pose.rotation.toRotationMatrix() * Eigen::Vector3d(1, -1, -1).asDiagonal();
  t.block<3, 1>(0, 3) = pose.position;
  return t;
}

}  // namespace sg3d
