#include "attributes/shape.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/convex_hull_3.h>
#include <CGAL/min_quadrilateral_2.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace sg3d {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point3 = K::Point_3;
using Point2 = K::Point_2;

std::vector<Point2> Hull2(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Point2> in, out;
  in.reserve(points.size());
  for (const auto& p : points) in.emplace_back(p.x(), p.y());
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(out));
  return out;  // counter-clockwise
}

}  // namespace

std::vector<Eigen::Vector3d> FaceVertices(const Mesh& mesh, const std::vector<uint32_t>& faces) {
  std::vector<uint32_t> ids;
  ids.reserve(faces.size() * 3);
  for (uint32_t f : faces) {
    for (int k = 0; k < 3; ++k) ids.push_back(mesh.faces[3 * f + k]);
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::vector<Eigen::Vector3d> out;
  out.reserve(ids.size());
  for (uint32_t v : ids) out.push_back(mesh.Vertex(v));
  return out;
}

double ConvexHullVolume(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) return 0.0;
  std::vector<Point3> in;
  in.reserve(points.size());
  for (const auto& p : points) in.emplace_back(p.x(), p.y(), p.z());
  // convex_hull_3 into a Surface_mesh gives a closed triangle mesh when the points span 3D; for
  // coplanar points it gives a polygon, which encloses nothing.
  CGAL::Surface_mesh<Point3> hull;
  CGAL::convex_hull_3(in.begin(), in.end(), hull);
  if (!CGAL::is_closed(hull) || !CGAL::is_triangle_mesh(hull) || hull.number_of_faces() < 4) {
    return 0.0;
  }
  // Six times the volume, Σ a · (b × c) over the hull's faces, summed exactly: convex_hull_3
  // returns its faces (and splits coplanar ones) in a run-dependent order, and a floating-point
  // sum would then differ in the last bits from run to run. The exact sum is one number.
  using Q = CGAL::Exact_rational;
  Q six_volume = 0;
  for (const auto f : hull.faces()) {
    const auto h = hull.halfedge(f);
    const Point3& a = hull.point(hull.source(h));
    const Point3& b = hull.point(hull.target(h));
    const Point3& c = hull.point(hull.target(hull.next(h)));
    const Q ax = a.x(), ay = a.y(), az = a.z(), bx = b.x(), by = b.y(), bz = b.z(), cx = c.x(),
            cy = c.y(), cz = c.z();
    six_volume += ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx);
  }
  return std::abs(CGAL::to_double(six_volume)) / 6.0;
}

double FootprintArea(const std::vector<Eigen::Vector3d>& points) {
  const std::vector<Point2> hull = Hull2(points);
  if (hull.size() < 3) return 0.0;
  return std::abs(CGAL::polygon_area_2(hull.begin(), hull.end(), K()));
}

OrientedBox UprightOrientedBox(const std::vector<Eigen::Vector3d>& points) {
  OrientedBox box;
  if (points.empty()) return box;
  double z0 = std::numeric_limits<double>::infinity(), z1 = -z0;
  for (const auto& p : points) {
    z0 = std::min(z0, p.z());
    z1 = std::max(z1, p.z());
  }
  const std::vector<Point2> hull = Hull2(points);
  double angle = 0, cx = points[0].x(), cy = points[0].y(), sx = 0, sy = 0;
  if (hull.size() >= 3) {
    std::vector<Point2> rect;
    CGAL::min_rectangle_2(hull.begin(), hull.end(), std::back_inserter(rect));
    const Eigen::Vector2d r0(rect[0].x(), rect[0].y()), r1(rect[1].x(), rect[1].y()),
        r2(rect[2].x(), rect[2].y());
    Eigen::Vector2d e0 = r1 - r0, e1 = r2 - r1;
    angle = std::atan2(e0.y(), e0.x());
    sx = e0.norm();
    sy = e1.norm();
    // Bring the angle into [0, 90°): a quarter turn swaps the extents.
    while (angle < 0) angle += M_PI / 2, std::swap(sx, sy);
    while (angle >= M_PI / 2) angle -= M_PI / 2, std::swap(sx, sy);
    const Eigen::Vector2d c = 0.5 * (r0 + r2);
    cx = c.x();
    cy = c.y();
  } else if (hull.size() == 2) {
    const Eigen::Vector2d a(hull[0].x(), hull[0].y()), b(hull[1].x(), hull[1].y());
    const Eigen::Vector2d d = b - a;
    angle = std::atan2(d.y(), d.x());
    sx = d.norm();
    while (angle < 0) angle += M_PI / 2, std::swap(sx, sy);
    while (angle >= M_PI / 2) angle -= M_PI / 2, std::swap(sx, sy);
    cx = 0.5 * (a.x() + b.x());
    cy = 0.5 * (a.y() + b.y());
  }
  box.center = {cx, cy, 0.5 * (z0 + z1)};
  box.size = {sx, sy, z1 - z0};
  box.world_from_box = Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
  return box;
}

int64_t VoxelKey(int64_t i, int64_t j, int64_t k) {
  constexpr int64_t kOffset = int64_t{1} << 20, kMask = (int64_t{1} << 21) - 1;
  return (((i + kOffset) & kMask) << 42) | (((j + kOffset) & kMask) << 21) |
         ((k + kOffset) & kMask);
}

void DecodeVoxelKey(int64_t key, int64_t* i, int64_t* j, int64_t* k) {
  constexpr int64_t kOffset = int64_t{1} << 20, kMask = (int64_t{1} << 21) - 1;
  *i = ((key >> 42) & kMask) - kOffset;
  *j = ((key >> 21) & kMask) - kOffset;
  *k = (key & kMask) - kOffset;
}

std::vector<int64_t> SurfaceVoxels(const Mesh& mesh, const std::vector<uint32_t>& faces, double s) {
  std::vector<int64_t> keys;
  keys.reserve(faces.size() * 2);
  for (uint32_t f : faces) {
    const Eigen::Vector3d a = mesh.FaceVertex(f, 0), b = mesh.FaceVertex(f, 1),
                          c = mesh.FaceVertex(f, 2);
    const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    int64_t i0[3], i1[3];
    for (int d = 0; d < 3; ++d) {
      i0[d] = static_cast<int64_t>(std::floor(lo[d] / s));
      i1[d] = static_cast<int64_t>(std::floor(hi[d] / s));
    }
    if (i0[0] == i1[0] && i0[1] == i1[1] && i0[2] == i1[2]) {  // inside one voxel
      keys.push_back(VoxelKey(i0[0], i0[1], i0[2]));
      continue;
    }
    const K::Triangle_3 tri(Point3(a.x(), a.y(), a.z()), Point3(b.x(), b.y(), b.z()),
                            Point3(c.x(), c.y(), c.z()));
    for (int64_t i = i0[0]; i <= i1[0]; ++i) {
      for (int64_t j = i0[1]; j <= i1[1]; ++j) {
        for (int64_t k = i0[2]; k <= i1[2]; ++k) {
          const K::Iso_cuboid_3 cell(Point3(i * s, j * s, k * s),
                                     Point3((i + 1) * s, (j + 1) * s, (k + 1) * s));
          if (CGAL::do_intersect(tri, cell)) keys.push_back(VoxelKey(i, j, k));
        }
      }
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

struct DistanceTree::Impl {
  using Triangles = std::vector<K::Triangle_3>;
  using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
  Triangles triangles;
  Tree tree;
};

DistanceTree::DistanceTree(const Mesh& mesh, const std::vector<uint32_t>& faces) : impl_(new Impl) {
  impl_->triangles.reserve(faces.size());
  for (uint32_t f : faces) {
    Point3 p[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = mesh.FaceVertex(f, k);
      p[k] = Point3(v.x(), v.y(), v.z());
      box_.extend(v);
    }
    impl_->triangles.emplace_back(p[0], p[1], p[2]);
  }
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  if (!impl_->triangles.empty()) {
    // Build both trees now: CGAL builds them lazily on the first query, which would race
    // when several threads query one tree.
    impl_->tree.build();
    impl_->tree.accelerate_distance_queries();
    impl_->tree.squared_distance(impl_->triangles[0].vertex(0));
  }
}

DistanceTree::~DistanceTree() { delete impl_; }

double DistanceTree::MinDistance(const std::vector<Eigen::Vector3d>& points,
                                 double upper_bound) const {
  double best2 = upper_bound * upper_bound;
  if (impl_->triangles.empty()) return std::numeric_limits<double>::infinity();
  // The point nearest to the box gives a first bound; then only points whose box distance
  // is below the bound can do better, nearest first.
  size_t nearest = points.size();
  double nearest_d2 = best2;
  for (size_t i = 0; i < points.size(); ++i) {
    const double d2 = box_.squaredExteriorDistance(points[i]);
    if (d2 < nearest_d2) nearest = i, nearest_d2 = d2;
  }
  if (nearest == points.size()) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d& q = points[nearest];
  // Each query starts from the last closest point (a hint): neighbouring points have nearby
  // answers, and a good hint prunes most of the tree.
  Point3 hint = impl_->tree.closest_point(Point3(q.x(), q.y(), q.z()));
  best2 = std::min(best2, CGAL::squared_distance(Point3(q.x(), q.y(), q.z()), hint));
  bool found = best2 < upper_bound * upper_bound;
  std::vector<std::pair<double, size_t>> order;
  for (size_t i = 0; i < points.size(); ++i) {
    const double d2 = box_.squaredExteriorDistance(points[i]);
    if (d2 < best2 && i != nearest) order.emplace_back(d2, i);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [box_d2, i] : order) {
    if (box_d2 >= best2) break;
    const Point3 p(points[i].x(), points[i].y(), points[i].z());
    hint = impl_->tree.closest_point(p, hint);
    const double d2 = CGAL::squared_distance(p, hint);
    if (d2 < best2) {
      best2 = d2;
      found = true;
    }
  }
  return found ? std::sqrt(best2) : std::numeric_limits<double>::infinity();
}

}  // namespace sg3d
