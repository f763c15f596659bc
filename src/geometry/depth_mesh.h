// A triangle mesh made from a depth panorama, as depth cameras and scanners make theirs: one
// vertex on the ray through each pixel centre, at that pixel's depth, and two triangles per
// 2 × 2 block of pixels whose depths agree. Such meshes put vertices exactly on the pixel rays
// of the panorama they came from, the hardest case for ray casting (docs/CONVENTIONS.md).
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/camera.h"
#include "geometry/mesh.h"

namespace sg3d {

struct DepthMeshOptions {
  // A 2 × 2 block whose nearest and farthest depths differ by more than this fraction of the
  // nearest is a depth jump (an object's silhouette against what is behind): no triangles
  // there, as a scanner leaves a gap rather than a skin from the object to the wall.
  double max_jump = 0.05;
  // A triangle seen at a grazing angle, its normal within this cosine of perpendicular to the
  // ray to its centre, is a skin across a silhouette that the jump test let through (a thing
  // 10 cm in front of a wall 2 m away is a 5 % jump): dropped, as depth-fusion pipelines drop
  // them. 0.1 is 84°: a floor stays up to 14 m from a camera 1.5 m above it.
  double min_view_cosine = 0.1;
  // Close the two pole caps (a fan from each first and last pixel row to a vertex on the
  // pole at the row's mean depth), so that the mesh of a closed room is closed.
  bool close_poles = true;
};

// `depth` holds width × height distances along each pixel's ray in metres, row-major; a value
// that is not finite and positive is a hole (no vertex, no triangle touching it). Vertices in
// the world frame through `world_from_camera`. The equirectangular image wraps in longitude:
// the last column joins the first. `vertex_pixel`, if given, receives each vertex's pixel index
// (row-major), or kNoPixel for the two pole vertices.
inline constexpr uint32_t kNoPixel = 0xFFFFFFFFu;
Mesh MeshFromDepthPanorama(const std::vector<float>& depth, const EquirectangularModel& model,
                           const Pose& world_from_camera, const DepthMeshOptions& options = {},
                           std::vector<uint32_t>* vertex_pixel = nullptr);

}  // namespace sg3d
