// The `centernet` detector backend: CenterNet boxes on each frame, cut into masks with the
// registered mesh (the dominant foreground depth layer inside the box), or by GrabCut in 2D
// where the mesh has nothing inside the box (docs/FRAMING.md).
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "detect/detector.h"
#include "geometry/mesh.h"

namespace sg3d {

struct CenterNetOptions {
  std::string model_dir;          // empty: DefaultCenterNetDir()
  double decode_threshold = 0.3;  // heatmap peaks kept before the stage's score threshold
  // Mask from the mesh: the box's pixels are cast into the mesh; the dominant depth is the
  // fullest window of width max(5 cm, bin_fraction × median depth); pixels within
  // max(min_half_depth_m, depth_extent × the box's width in metres at that depth) of it form
  // the mask (an object is about as deep as it is wide).
  double bin_fraction = 0.03;
  double min_half_depth_m = 0.2;
  double depth_extent = 0.5;
};

class RaycastScene;

// The mask of a box from the mesh: the box's pixels of a frame taken from a panorama at
// `world_from_pano` are cast into `scene` and the dominant depth layer is kept (see
// CenterNetOptions). Empty if no ray in the box hits the mesh.
std::optional<Rle> DepthLayerMask(const RaycastScene& scene, const Pose& world_from_pano,
                                  const FrameSpec& spec, const Detection& box,
                                  const CenterNetOptions& options);

// `mesh` may be empty: then every mask comes from GrabCut.
std::unique_ptr<Detector> MakeCenterNetDetector(const CenterNetOptions& options, Mesh mesh);

}  // namespace sg3d
