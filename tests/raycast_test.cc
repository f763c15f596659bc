#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry/depth_mesh.h"
#include "raycast/raycast_scene.h"
#include "tests/test_support.h"

namespace sg3d {
namespace {

using testing::BoxMesh;

Ray MakeRay(Eigen::Vector3f o, Eigen::Vector3f d) {
  Ray r;
  r.origin = o;
  r.direction = d;
  return r;
}

TEST(Raycast, CubeFirstAndAllHits) {
  const Mesh cube = BoxMesh({0, 0, 0}, {1, 1, 1});
  const RaycastScene scene(cube);
  EXPECT_EQ(scene.NumFaces(), 12u);
  const std::vector<Ray> rays = {MakeRay({0.5f, 0.3f, -1}, {0, 0, 1}),
                                 MakeRay({0.5f, 0.3f, -1}, {0, 0, -1}),
                                 MakeRay({-2, 0.5f, 0.3f}, {2, 0, 0})};  // t scales with |d|
  const auto hits = scene.FirstHits(rays);
  EXPECT_NEAR(hits[0].t, 1.0f, 1e-6);
  EXPECT_LT(cube.FaceCross(hits[0].face).normalized().z(), -0.99);  // the bottom face
  EXPECT_EQ(hits[1].face, kInvalidFace);
  EXPECT_TRUE(std::isinf(hits[1].t));
  EXPECT_NEAR(hits[2].t, 1.0f, 1e-6);

  std::vector<uint32_t> offsets;
  std::vector<RayHit> all;
  scene.AllHits(rays.data(), rays.size(), &offsets, &all);
  ASSERT_EQ(offsets.size(), 4u);
  ASSERT_EQ(offsets[1] - offsets[0], 2u);  // in at z = 0, out at z = 1
  EXPECT_NEAR(all[0].t, 1.0f, 1e-6);
  EXPECT_NEAR(all[1].t, 2.0f, 1e-6);
  EXPECT_EQ(offsets[2] - offsets[1], 0u);
  EXPECT_EQ(offsets[3] - offsets[2], 2u);
}

TEST(Raycast, TwoBoxesOneBehindTheOther) {
  Mesh scene_mesh = BoxMesh({0, 0, 2}, {1, 1, 3});     // near box: faces 0..11
  scene_mesh.Append(BoxMesh({-1, -1, 5}, {2, 2, 6}));  // far box: faces 12..23
  const RaycastScene scene(scene_mesh);
  // Through both boxes, and past the near one (it is only 1 m wide).
  // (Off the quads' diagonals: a ray through an edge shared by two triangles hits both.)
  std::vector<Ray> rays = {MakeRay({0.3f, 0.6f, 0}, {0, 0, 1}),
                           MakeRay({1.5f, 1.2f, 0}, {0, 0, 1})};
  const auto first = scene.FirstHits(rays);
  EXPECT_NEAR(first[0].t, 2.0f, 1e-6);
  EXPECT_LT(first[0].face, 12u);
  EXPECT_NEAR(first[1].t, 5.0f, 1e-6);
  EXPECT_GE(first[1].face, 12u);

  std::vector<uint32_t> offsets;
  std::vector<RayHit> all;
  scene.AllHits(rays.data(), rays.size(), &offsets, &all);
  ASSERT_EQ(offsets[1], 4u);
  const float expected[] = {2, 3, 5, 6};
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(all[k].t, expected[k], 1e-6) << k;
    EXPECT_EQ(all[k].face < 12u, k < 2) << k;  // near box first, then the far one
  }
  EXPECT_EQ(offsets[2] - offsets[1], 2u);

  // tnear / tfar bound the search.
  rays[0].tnear = 2.5f;
  rays[0].tfar = 5.5f;
  const auto bounded = scene.FirstHits(rays);
  EXPECT_NEAR(bounded[0].t, 3.0f, 1e-6);
  scene.AllHits(rays.data(), 1, &offsets, &all);
  EXPECT_EQ(offsets[1], 2u);  // t = 3 and t = 5
}

TEST(Raycast, BatchesOfAnySizeMatchOneByOne) {
  Mesh m = BoxMesh({0, 0, 0}, {1, 1, 1});
  m.Append(BoxMesh({2, 0, 0}, {3, 2, 1}));
  const RaycastScene scene(m);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<Ray> rays(1003);  // not a multiple of the packet size
  for (auto& r : rays) r = MakeRay({u(rng) * 4, u(rng) * 4, 3}, {u(rng), u(rng), -1});
  const auto batch = scene.FirstHits(rays);
  for (size_t i = 0; i < rays.size(); ++i) {
    const auto one = scene.FirstHits(std::vector<Ray>{rays[i]});
    EXPECT_EQ(one[0].face, batch[i].face) << i;
    EXPECT_FLOAT_EQ(one[0].t, batch[i].t) << i;
  }
  std::vector<uint32_t> offsets;
  std::vector<RayHit> all;
  scene.AllHits(rays.data(), rays.size(), &offsets, &all);
  for (size_t i = 0; i < rays.size(); ++i) {
    if (batch[i].face == kInvalidFace) {
      EXPECT_EQ(offsets[i + 1], offsets[i]);
    } else {
      ASSERT_GT(offsets[i + 1], offsets[i]);
      EXPECT_EQ(all[offsets[i]].face, batch[i].face);  // the first of all hits is the first hit
      for (uint32_t k = offsets[i] + 1; k < offsets[i + 1]; ++k) {
        EXPECT_LE(all[k - 1].t, all[k].t);
      }
    }
  }
}

TEST(Raycast, PanoramaRaysLookWhereTheModelSays) {
  const Pose pose = LevelPose({0.5, 0.5, 0.5}, 0.0);  // inside the cube, looking along +x
  const EquirectangularModel model(64, 32);
  const auto rays = RaycastScene::PanoramaRays(pose, model);
  ASSERT_EQ(rays.size(), 64u * 32u);
  // Pixel (32, 16) has its centre half a pixel right of and below straight ahead.
  const Eigen::Vector3d d = rays[16 * 64 + 32].direction.cast<double>();
  EXPECT_GT(d.x(), 0.99);
  const RaycastScene scene(BoxMesh({0, 0, 0}, {1, 1, 1}));
  for (const auto& h : scene.FirstHits(rays)) {
    EXPECT_NE(h.face, kInvalidFace);  // from inside a closed box every ray hits
    EXPECT_GE(h.t, 0.5f - 1e-5f);
    EXPECT_LE(h.t, std::sqrt(0.75f) + 1e-5f);
  }
}

TEST(Raycast, TiledImageCastEqualsRayArrays) {
  Mesh m = BoxMesh({-3, -3, -1}, {3, 3, 2});  // a room around the camera
  m.Append(BoxMesh({1, -0.5, -1}, {1.5, 0.5, 0.3}));
  const RaycastScene scene(m);
  const Pose pose = LevelPose({0.2, 0.1, 0.5}, 0.4);
  const EquirectangularModel pano(66, 33);  // not a multiple of the tile size
  std::vector<RayHit> tiled(66 * 33);
  scene.FirstHitsImage(pose, pano, tiled.data());
  const auto flat = scene.FirstHits(RaycastScene::PanoramaRays(pose, pano));
  const PinholeModel pin = PinholeModel::FromFov(37, 1.2);
  std::vector<RayHit> tiled_pin(37 * 37);
  scene.FirstHitsImage(pose, pin, tiled_pin.data());
  const auto flat_pin = scene.FirstHits(RaycastScene::PinholeRays(pose, pin));
  for (size_t i = 0; i < flat.size(); ++i) {
    EXPECT_EQ(tiled[i].face, flat[i].face) << i;
    EXPECT_FLOAT_EQ(tiled[i].t, flat[i].t) << i;
  }
  for (size_t i = 0; i < flat_pin.size(); ++i) EXPECT_EQ(tiled_pin[i].face, flat_pin[i].face);
  // Unit rays: t is the distance, here to the box's inside from within.
  for (const auto& h : tiled) EXPECT_GT(h.t, 0.4f);
}

TEST(Raycast, EmptySceneMissesEverything) {
  const RaycastScene scene(Mesh{});
  const auto hits = scene.FirstHits(std::vector<Ray>{MakeRay({0, 0, 0}, {0, 0, 1})});
  EXPECT_EQ(hits[0].face, kInvalidFace);
}


// A depth panorama's own mesh puts a vertex exactly on every pixel-centre ray (as depth cameras
// and scanners do): casting those rays again must hit the mesh at every pixel, at the depth it
// was made from. When the test was written, 13 349 of these 131 072 rays slipped through with
// neither the robust scene nor the re-cast of misses, 282 with the robust scene alone.
TEST(Raycast, RaysThroughTheVerticesOfADepthMadeMeshAllHit) {
  const Mesh room = BoxMesh({0, 0, 0}, {4.1, 3.3, 2.6});
  Pose pose;
  pose.position = {1.37, 1.13, 1.42};
  pose.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX());  // y down → z up
  const EquirectangularModel model(512, 256);
  const size_t n = 512 * 256;
  std::vector<RayHit> hits(n);
  RaycastScene(room).FirstHitsImage(pose, model, hits.data());
  std::vector<float> depth(n);
  for (size_t i = 0; i < n; ++i) {
    ASSERT_NE(hits[i].face, kInvalidFace);
    depth[i] = hits[i].t;
  }
  const Mesh scan = MeshFromDepthPanorama(depth, model, pose);
  ASSERT_EQ(scan.NumVertices(), n + 2);  // a vertex per pixel and the two poles
  const RaycastScene scene(scan);
  scene.FirstHitsImage(pose, model, hits.data());
  size_t misses = 0;
  double worst = 0;
  for (size_t i = 0; i < n; ++i) {
    if (hits[i].face == kInvalidFace) {
      ++misses;
    } else {
      worst = std::max(worst, std::abs(double(hits[i].t) - depth[i]));
    }
  }
  EXPECT_EQ(misses, 0u);
  EXPECT_LT(worst, 1e-4);  // metres: the hit is the vertex itself

  // All hits: every ray finds the surface at least once (the room is closed, one layer).
  std::vector<uint32_t> offsets;
  std::vector<RayHit> all;
  scene.AllHitsImage(pose, model, &offsets, &all);
  size_t empty = 0;
  for (size_t i = 0; i < n; ++i) empty += offsets[i + 1] == offsets[i];
  EXPECT_EQ(empty, 0u);
}

// The depth mesh leaves a gap at a depth jump, as scanners do: a thing at 2 m over a wall at 3 m
// gets no triangle from one to the other, and every other 2 × 2 block gets its two.
TEST(DepthMesh, NoSkinAcrossADepthJump) {
  const EquirectangularModel model(64, 32);
  std::vector<float> depth(64 * 32, 3.0f);
  for (int y = 0; y < 32; ++y) {
    for (int x = 20; x < 30; ++x) depth[y * 64 + x] = 2.0f;  // columns 20..29: the thing
  }
  const Mesh m = MeshFromDepthPanorama(depth, model, Pose{}, {}, nullptr);
  size_t across = 0, fans = 0;
  for (size_t f = 0; f < m.NumFaces(); ++f) {
    if (std::max({m.faces[3 * f], m.faces[3 * f + 1], m.faces[3 * f + 2]}) >= 64 * 32) {
      ++fans;  // a pole fan's: the pole is at the row's mean depth, no jump test there
      continue;
    }
    double lo = 1e9, hi = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = m.FaceVertex(f, k).norm();
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    across += hi - lo > 0.5;
  }
  EXPECT_EQ(across, 0u);
  // 64 blocks a row of which 2 straddle the jump, 31 rows, 2 triangles each; a fan triangle per
  // column at each pole, less the few at the jump seen edge-on.
  EXPECT_EQ(m.NumFaces() - fans, size_t(62 * 31 * 2));
  EXPECT_GE(fans, 120u);
  EXPECT_LE(fans, 128u);
}

}  // namespace
}  // namespace sg3d
