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
  double flag_depth_m = 0.05;     // a posed image's median depth residual above this flags it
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
  // A posed image with a depth image (camera.depth_path, as its reader found it; before schema
  // 14 the one beside the image): the depth along the camera's z against the mesh's cast from
  // the pose through the lens, over the pixels where both have one.
  std::string depth_image;        // the file read ("" none)
  std::string depth_note;         // why it was not compared, if it was not
  size_t depth_pixels = 0;        // pixels compared
  double depth_median_m = 0;      // median |image depth − mesh depth|, m
  double depth_within_5cm = 0;    // share of those pixels within 5 cm
  bool flagged = false;           // misalignment over flag_deg, or depth over flag_depth_m
  std::string overlay;            // the picture written, if any
};

std::vector<CameraCheck> CheckRegistration(db::Database& db, const CheckOptions& options);

// One camera's check as a JSON object (sg3d check --json prints an array of them; sg3d serve's
// /api/cameras/ID/check answers one).
std::string CheckToJson(const CameraCheck& check);

}  // namespace sg3d
