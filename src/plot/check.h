// sg3d check (docs/CHECK.md): does each panorama's pose line up with the mesh? The mesh's depth
// and crease edges, cast from the pose, are aligned with the image's own edges: the rotation
// that best aligns them (a chamfer match over the image's edge distance map) is the camera's
// misalignment, in degrees and in pixels at the equator. A right pose needs none.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"

namespace sg3d {

struct CheckOptions {
  std::optional<int64_t> camera;  // only this panorama (default: every one)
  std::string overlay_dir;        // write <camera>-check.png overlays here ("" none)
  double flag_deg = 0.5;          // a median misalignment above this flags the camera
  bool use_refined = false;       // check the project stage's refined pose instead
};

struct CameraCheck {
  int64_t camera_id = 0;
  std::string name;
  size_t edge_samples = 0;        // mesh edge points compared
  double misalignment_deg = 0;    // angle of the rotation that best aligns the edges
  double misalignment_px = 0;     // the same in pixels at the equator (width / 360° per degree)
  double chamfer_px = 0;          // mean distance to the nearest image edge (capped), as posed
  double chamfer_aligned_px = 0;  // and after that rotation
  bool flagged = false;           // misalignment over CheckOptions::flag_deg
  std::string overlay;            // the picture written, if any
};

std::vector<CameraCheck> CheckRegistration(db::Database& db, const CheckOptions& options);

}  // namespace sg3d
