// The camera of a lazy query (docs/QUERY.md): a stored camera, or an ad-hoc one
// given as JSON text. World frame, metres; camera axes x right, y down, z forward.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "db/database.h"
#include "geometry/camera.h"
#include "util/limits.h"

namespace sg3d::query {

// Resolution cap (util/limits.h): a query camera has at most 8192 pixels a side and 4096 × 2048
// pixels in all; its cost in time and memory grows with its pixels.
inline constexpr int kMaxSide = limits::kMaxImageSide;
inline constexpr int64_t kMaxPixels = limits::kMaxImagePixels;

struct CameraSpec {
  Pose world_from_camera;
  bool panorama = false;  // equirectangular (W = 2H) or pinhole
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pinhole intrinsics, pixels
  Distortion distortion;                  // pinhole lens distortion (OpenCV's k1 k2 p1 p2 k3)
  std::optional<int64_t> camera_id;       // a stored camera's id
  // Canonical text of the camera: equal specs give equal keys (the cache's key).
  std::string Key() const;
  PinholeModel Pinhole() const { return {width, height, fx, fy, cx, cy, distortion}; }
  EquirectangularModel Panorama() const { return {width, height}; }
};

// A stored camera by id; fails naming the id if there is none.
CameraSpec StoredCamera(db::Database& db, int64_t id);
// The stored camera of that name (camera.name), else of that id (db::FindCamera); fails naming
// it and the database if none.
CameraSpec NamedCamera(db::Database& db, const std::string& id_or_name);

// The pinhole camera `model` turned by `pano_from_frame` (camera directions of the frame to
// those of the panorama) at a panorama posed `world_from_pano`: a frame of the frame stage,
// whose sampled pixels are this camera's (framing/frame_set.h: FrameSpec::PanoFromFrame, Model).
CameraSpec FrameCamera(const Pose& world_from_pano, const Eigen::Matrix3d& pano_from_frame,
                       const PinholeModel& model);

// An ad-hoc camera from JSON (docs/QUERY.md):
//   {"position": [x, y, z],
//    "yaw": deg, "pitch": deg, "roll": deg      -- or "look_at": [x, y, z] (+ "roll"),
//                                               -- or "rotation": [w, x, y, z]
//    "projection": "pinhole" | "equirectangular",
//    "fov": deg (pinhole, horizontal; default 90) or "intrinsics": {fx, fy, cx, cy}
//                                                   (+ optional k1, k2, p1, p2, k3),
//    "width": px, "height": px}
// Fails with a message naming the field and what was expected.
CameraSpec CameraFromJson(const std::string& text);

}  // namespace sg3d::query
