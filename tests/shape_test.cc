// Shape measures against analytic values: hull volume, footprint, upright box, surface voxels,
// surface distance.
#include "attributes/shape.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "tests/test_support.h"

namespace sg3d {
namespace {

using testing::BoxMesh;

std::vector<Eigen::Vector3d> Points(const Mesh& m) {
  std::vector<Eigen::Vector3d> p;
  for (size_t v = 0; v < m.NumVertices(); ++v) p.push_back(m.Vertex(v));
  return p;
}

std::vector<uint32_t> AllFaces(const Mesh& m) {
  std::vector<uint32_t> f(m.NumFaces());
  std::iota(f.begin(), f.end(), 0u);
  return f;
}

TEST(Shape, BoxOneByTwoByThree) {
  const Mesh box = BoxMesh({0.05, 0.05, 0.05}, {1.05, 2.05, 3.05});
  const auto pts = Points(box);
  EXPECT_NEAR(ConvexHullVolume(pts), 6.0, 1e-5);
  EXPECT_NEAR(FootprintArea(pts), 2.0, 1e-5);
  const OrientedBox o = UprightOrientedBox(pts);
  EXPECT_NEAR(o.size.x(), 1.0, 1e-6);
  EXPECT_NEAR(o.size.y(), 2.0, 1e-6);
  EXPECT_NEAR(o.size.z(), 3.0, 1e-5);
  EXPECT_TRUE(o.center.isApprox(Eigen::Vector3d(0.55, 1.05, 1.55), 1e-6));
  EXPECT_NEAR(o.world_from_box.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-6);
}

TEST(Shape, RotatedBoxKeepsItsExtentsAndYaw) {
  Mesh box = BoxMesh({-0.5, -1.0, 0.0}, {0.5, 1.0, 3.0});
  const Eigen::Matrix3d r = Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).matrix();
  for (size_t v = 0; v < box.NumVertices(); ++v) {
    const Eigen::Vector3d p = r * box.Vertex(v) + Eigen::Vector3d(4, 5, 0);
    for (int k = 0; k < 3; ++k) box.vertices[3 * v + k] = static_cast<float>(p[k]);
  }
  const auto pts = Points(box);
  const OrientedBox o = UprightOrientedBox(pts);
  EXPECT_NEAR(o.size.x(), 1.0, 1e-5);
  EXPECT_NEAR(o.size.y(), 2.0, 1e-5);
  EXPECT_NEAR(o.size.z(), 3.0, 1e-5);
  const Eigen::AngleAxisd aa(o.world_from_box);
  EXPECT_NEAR(aa.angle(), M_PI / 6, 1e-5);
  EXPECT_NEAR(o.center.x(), 4.0, 1e-5);
  EXPECT_NEAR(o.center.y(), 5.0, 1e-5);
  // The footprint's hull is the rotated rectangle; the volume does not change with yaw.
  EXPECT_NEAR(FootprintArea(pts), 2.0, 1e-5);
  EXPECT_NEAR(ConvexHullVolume(pts), 6.0, 1e-5);
}

TEST(Shape, FlatAndTinyPointSetsEncloseNothing) {
  std::vector<Eigen::Vector3d> square = {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}, {0.5, 0.5, 1}};
  EXPECT_EQ(ConvexHullVolume(square), 0.0);
  EXPECT_NEAR(FootprintArea(square), 1.0, 1e-12);
  EXPECT_EQ(ConvexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), 0.0);
  EXPECT_EQ(FootprintArea({{0, 0, 0}, {1, 1, 0}}), 0.0);
}

TEST(Shape, SurfaceVoxelsOfABoxAreItsShell) {
  // Faces at voxel centres (0.05 + 0.1 k): the surface touches 11 × 21 × 31 voxels minus the
  // 9 × 19 × 29 inside.
  const Mesh box = BoxMesh({0.05, 0.05, 0.05}, {1.05, 2.05, 3.05});
  const auto v = SurfaceVoxels(box, AllFaces(box), 0.1);
  EXPECT_EQ(v.size(), 11u * 21 * 31 - 9u * 19 * 29);
  int64_t i, j, k;
  DecodeVoxelKey(v.front(), &i, &j, &k);
  EXPECT_EQ(i, 0);
  EXPECT_EQ(j, 0);
  EXPECT_EQ(k, 0);
  // Negative coordinates pack and unpack.
  DecodeVoxelKey(VoxelKey(-7, 3, -1000), &i, &j, &k);
  EXPECT_EQ(i, -7);
  EXPECT_EQ(j, 3);
  EXPECT_EQ(k, -1000);
  // A coarser grid: 0.5 m, faces at 0.05 / 1.05 / 2.05 / 3.05 → x 0..2, y 0..4, z 0..6.
  EXPECT_EQ(SurfaceVoxels(box, AllFaces(box), 0.5).size(), 3u * 5 * 7 - 1u * 3 * 5);
}

TEST(Shape, SurfaceDistanceBetweenBoxes) {
  Mesh m = BoxMesh({0, 0, 0}, {1, 1, 1});
  const size_t first = m.NumFaces();
  m.Append(BoxMesh({1.5, 0.2, 0.2}, {2.5, 0.8, 0.8}));  // 0.5 m apart along x
  const size_t second = m.NumFaces();
  m.Append(BoxMesh({2, 2, 0}, {3, 3, 1}));  // corner to corner: √2 from the first
  std::vector<uint32_t> a(first), b(second - first), c(m.NumFaces() - second);
  std::iota(a.begin(), a.end(), 0u);
  std::iota(b.begin(), b.end(), static_cast<uint32_t>(first));
  std::iota(c.begin(), c.end(), static_cast<uint32_t>(second));
  auto verts = [&](const std::vector<uint32_t>& faces) {
    std::vector<Eigen::Vector3d> out;
    for (uint32_t f : faces) {
      for (int k = 0; k < 3; ++k) out.push_back(m.FaceVertex(f, k));
    }
    return out;
  };
  const DistanceTree ta(m, a), tb(m, b), tc(m, c);
  // b's vertices are not the closest points on a's face: a's vertices are not either; the
  // vertex–triangle pass in both directions finds 0.5.
  EXPECT_NEAR(std::min(ta.MinDistance(verts(b), INFINITY), tb.MinDistance(verts(a), INFINITY)), 0.5,
              1e-6);
  EXPECT_NEAR(std::min(ta.MinDistance(verts(c), INFINITY), tc.MinDistance(verts(a), INFINITY)),
              std::sqrt(2.0), 1e-6);
  // An upper bound below the true distance finds nothing.
  EXPECT_TRUE(std::isinf(ta.MinDistance(verts(c), 1.0)));
}

}  // namespace
}  // namespace sg3d
