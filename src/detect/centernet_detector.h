// The `centernet` detector backend: CenterNet boxes on each frame, cut into masks with the
// registered mesh (the dominant foreground depth layer inside the box), or by GrabCut in 2D
// where the mesh has nothing inside the box (docs/FRAMING.md).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "detect/detector.h"
#include "geometry/mesh.h"

namespace sg3d {

struct CenterNetOptions {
  std::string model_dir;            // empty: DefaultCenterNetDir()
  std::string runtime = "xnnpack";  // or "opencv" (centernet.h)
  int input = 512;                  // side of the square input (multiple of 32; XNNPACK)
  double decode_threshold = 0.3;    // heatmap peaks kept before the stage's score threshold
  // Mask from the mesh: the box's pixels are cast into the mesh; the dominant depth is the
  // fullest window of width max(5 cm, bin_fraction × median depth); pixels within
  // max(min_half_depth_m, depth_extent × the box's width in metres at that depth) of it form
  // the mask (an object is about as deep as it is wide).
  double bin_fraction = 0.03;
  double min_half_depth_m = 0.2;
  double depth_extent = 0.5;
  // Trust from geometry: a box whose mesh surface no object of its class could be (too short,
  // flat where the class is never flat: geometry/object_prior.h), or that is a storey's floor,
  // is dropped. Boxes without a mesh mask are kept.
  bool geometry_prior = true;
};

class RaycastScene;

// The mask of a box from the mesh: the box's pixels of a frame taken from a panorama at
// `world_from_pano` are cast into `scene` and the dominant depth layer is kept (see
// CenterNetOptions). Empty if no ray in the box hits the mesh. `points`, if given, receives
// the mask's surface points (world frame, m): every pixel's, or a regular subset of at most
// kMaxShapePoints.
// With `structure` (per mesh face, geometry/structure.h), the box's mask is cut by the
// geometry: pixels on walls, floors and ceilings are left out before the layer is found, and of
// the layer only the largest piece connected without a depth jump is kept, so that a box's
// mask does not spill over the wall or ceiling beside a thin thing in front of it (a tv, a
// clock) or onto the thing next to it. `only_structure`, if given, is set when the box sees
// the mesh but nothing of it other than structure (then there is no mask).
std::optional<Rle> DepthLayerMask(const RaycastScene& scene, const Pose& world_from_pano,
                                  const FrameSpec& spec, const Detection& box,
                                  const CenterNetOptions& options,
                                  std::vector<Eigen::Vector3d>* points = nullptr,
                                  const std::vector<bool>* structure = nullptr,
                                  bool* only_structure = nullptr);
inline constexpr size_t kMaxShapePoints = 4096;

// The mesh points seen just outside a box: 48 rays along each side of the box grown by
// max(8 px, 15 % of its larger side), those inside the frame.
std::vector<Eigen::Vector3d> SurfaceAround(const RaycastScene& scene, const Pose& world_from_pano,
                                           const FrameSpec& spec, const Detection& box);

// Points around a flat surface this close to its plane (m) continue it.
inline constexpr double kPlaneContinues = 0.03;

// Why the surface `points` of a box of class `cls` cannot be that object, or "". Three rules
// (docs/FRAMING.md): shorter than the class's min_length_m (geometry/object_prior.h); flat,
// horizontal and within kFloorTolerance of one of `floor_z` (the floor); flat in an orientation
// the class is never flat in, and part of a larger flat surface: at least half of `around`
// (SurfaceAround) on its plane (a wall, not a refrigerator's door).
std::string GeometryProblem(const std::string& cls, const std::vector<Eigen::Vector3d>& points,
                            const std::vector<Eigen::Vector3d>& around,
                            const std::vector<double>& floor_z);

// `mesh` may be empty: then every mask comes from GrabCut.
std::unique_ptr<Detector> MakeCenterNetDetector(const CenterNetOptions& options, Mesh mesh);

}  // namespace sg3d
