// Shape measures of point sets and triangle sets (docs/ATTRIBUTES.md): convex-hull volume, footprint
// area, gravity-aligned oriented box, voxels a surface touches. CGAL stays inside shape.cc.
// All inputs and outputs are in the world frame, metres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "geometry/mesh.h"

namespace sg3d {

// The distinct vertices of `faces`, in index order.
std::vector<Eigen::Vector3d> FaceVertices(const Mesh& mesh, const std::vector<uint32_t>& faces);

// Volume of the 3D convex hull, m^3; 0 when the points are fewer than four or coplanar.
double ConvexHullVolume(const std::vector<Eigen::Vector3d>& points);

// Area of the 2D convex hull of the points projected on the floor plane (x, y), m^2.
double FootprintArea(const std::vector<Eigen::Vector3d>& points);

// Upright oriented box: the minimum-area rectangle around the footprint, extruded from the
// lowest to the highest point. `world_from_box` turns about +z only, by an angle in [0°, 90°);
// `size` is the extent along the box's own x, y, z.
struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Quaterniond world_from_box = Eigen::Quaterniond::Identity();
};
OrientedBox UprightOrientedBox(const std::vector<Eigen::Vector3d>& points);

// Voxels of the building-wide grid with cells [i s, (i + 1) s) per axis that the triangles
// `faces` of `mesh` touch (exact triangle–box overlap). Keys from VoxelKey; sorted, unique.
std::vector<int64_t> SurfaceVoxels(const Mesh& mesh, const std::vector<uint32_t>& faces,
                                   double voxel_size);
// 21 bits per axis, offset so that indices in [−2^20, 2^20) (±100 km at 0.1 m) pack uniquely.
int64_t VoxelKey(int64_t i, int64_t j, int64_t k);
void DecodeVoxelKey(int64_t key, int64_t* i, int64_t* j, int64_t* k);

// Distances to one triangle set of `mesh` (an AABB tree). The minimum surface distance of two
// sets is min(tree_a.MinDistance(vertices of b), tree_b.MinDistance(vertices of a)): exact
// unless the closest points lie inside an edge of each.
class DistanceTree {
 public:
  DistanceTree(const Mesh& mesh, const std::vector<uint32_t>& faces);
  ~DistanceTree();
  DistanceTree(const DistanceTree&) = delete;
  DistanceTree& operator=(const DistanceTree&) = delete;
  // Smallest distance from any of `points` to the triangles, skipping points whose distance
  // to the triangles' bounding box already exceeds the best found. Returns +inf for none.
  double MinDistance(const std::vector<Eigen::Vector3d>& points, double upper_bound) const;
  const Eigen::AlignedBox3d& Box() const { return box_; }

 private:
  struct Impl;
  Impl* impl_;
  Eigen::AlignedBox3d box_;
};

}  // namespace sg3d
