// Rectilinear frames sampled on a panorama (paper §4 "Framing"; docs/FRAMING.md,
// docs/CONVENTIONS.md).
//
// A frame is a square pinhole camera sharing the panorama's centre: yaw ψ turns it to the right
// (it looks at longitude ψ on the horizon), pitch θ > 0 tilts it up; horizontal = vertical FoV;
// focal f = (S/2) / tan(FoV/2). The frame's own axes follow the pinhole convention.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"

namespace sg3d {

struct FrameSpec {
  double yaw_deg = 0;
  double pitch_deg = 0;
  double fov_deg = 90;
  int size = 800;

  // A frame of a pinhole camera is a tile of the camera's own image, not a resampling: pixels
  // [x0, x0 + width) × [y0, y0 + height) of it, through the camera's lens (`model`, the
  // camera's model cropped: PinholeModel::Crop). Unset: a frame sampled from a panorama. The
  // "panorama" of the functions below is then the camera's image.
  struct Tile {
    int x0 = 0, y0 = 0;
    PinholeModel model{1, 1, 1, 1, 0, 0};
  };
  std::optional<Tile> tile;

  int Width() const { return tile ? tile->model.width() : size; }
  int Height() const { return tile ? tile->model.height() : size; }
  // "y-180_p-15_f75" (a tile: "x0_y0_w640_h480"): unique within a set, and part of the
  // frame's file name on export.
  std::string Suffix() const;
  PinholeModel Model() const {
    return tile ? tile->model : PinholeModel::FromFov(size, fov_deg * M_PI / 180.0);
  }
  // Rotation taking frame-camera directions to panorama-camera directions: R_y(ψ) R_x(θ);
  // the identity for a tile.
  Eigen::Matrix3d PanoFromFrame() const;
};

// The frames of a pinhole camera's image: "whole" (one frame, the image itself) or
// "tiles:S" (S × S tiles, overlapping evenly, as few as cover the image; an image side under
// S gives one tile that wide). Throws sg3d::Error for anything else.
std::vector<FrameSpec> ImageTiles(const PinholeModel& camera, const std::string& rule);

// The paper's verification view of an object (§3.5): the frame of a panorama posed
// `world_from_pano` centred on the object's box (world frame, m), wide enough for its whole box
// and 20 % more (the widest corner's tangent from the frame's axis × 1.2), within 10°–150°.
FrameSpec CropFrame(const Pose& world_from_pano, const Eigen::AlignedBox3d& box, int size);
// The same view on a posed pinhole image: the tile of the image (its own pixels, no
// resampling) over the projection of the box's corners, 20 % wider and taller about its
// centre, clipped to the image (the whole image where the box reaches behind the camera). None
// when the tile would be under 8 pixels a side (the box is out of the image).
std::optional<FrameSpec> ImageCropFrame(const Pose& world_from_camera, const PinholeModel& lens,
                                        const Eigen::AlignedBox3d& box);

// Named sets: "paper225" (yaw −180°…180° step 15°, both ends as in the official code; pitch
// −15°, 0°, 15°; FoV 75°, 90°, 105°; 800 px), "ring24" (yaw −180°…150° step 30°, pitch 0°, FoV
// 75° and 105°: the real detector's default, measured against paper225 in docs/BENCHMARKS.md),
// "cube6" (four horizontal 90° frames and straight up and down: the paper's baseline, no
// overlap), or a custom list "yaw:pitch:fov[:size],...".
// Throws sg3d::Error for an unknown name or a malformed list.
std::vector<FrameSpec> MakeFrameSet(const std::string& name);

}  // namespace sg3d
