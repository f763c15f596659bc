#include "geometry/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace sg3d {
namespace {

constexpr double kEps = 1e-9;

void ExpectNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double eps = kEps) {
  EXPECT_NEAR((a - b).norm(), 0.0, eps) << a.transpose() << " vs " << b.transpose();
}

TEST(Equirectangular, KnownDirections) {
  const EquirectangularModel m(2048, 1024);
  ExpectNear(m.PixelToRay(1024, 512), {0, 0, 1});  // centre looks along +z
  ExpectNear(m.PixelToRay(1536, 512), {1, 0, 0});  // a quarter turn right: +x
  ExpectNear(m.PixelToRay(512, 512), {-1, 0, 0});
  ExpectNear(m.PixelToRay(0, 512), {0, 0, -1});   // the seam looks backwards
  ExpectNear(m.PixelToRay(1024, 0), {0, -1, 0});  // top row: up is −y
  ExpectNear(m.PixelToRay(1024, 1024), {0, 1, 0});
  // Pixel (u, v) has its centre at (u + ½, v + ½): longitude 2π(u+½)/W − π.
  const Eigen::Vector3d d = m.PixelToRay(0 + 0.5, 511 + 0.5);
  const double lon = std::atan2(d.x(), d.z()), lat = std::asin(-d.y());
  EXPECT_NEAR(lon, 2 * M_PI * 0.5 / 2048 - M_PI, kEps);
  EXPECT_NEAR(lat, M_PI / 2 - M_PI * 511.5 / 1024, kEps);
}

TEST(Equirectangular, PixelRayPixelRoundTrip) {
  const EquirectangularModel m(2048, 1024);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ux(0, 2048), uy(0.01, 1023.99);
  for (int i = 0; i < 1000; ++i) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector2d p = m.RayToPixel(m.PixelToRay(x, y));
    double dx = p.x() - x;  // x wraps around at the seam
    if (dx > 1024) dx -= 2048;
    if (dx < -1024) dx += 2048;
    EXPECT_NEAR(dx, 0.0, 1e-7);
    EXPECT_NEAR(p.y(), y, 1e-7);
  }
  // And ray → pixel → ray for directions, scaled (RayToPixel accepts any length).
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d d(n(rng), n(rng), n(rng));
    const Eigen::Vector2d p = m.RayToPixel(3.0 * d);
    ExpectNear(m.PixelToRay(p.x(), p.y()), d.normalized(), 1e-9);
  }
}

TEST(Pinhole, FovAndRoundTrip) {
  const PinholeModel m = PinholeModel::FromFov(800, M_PI / 2);
  EXPECT_NEAR(m.fx(), 400.0, kEps);
  EXPECT_NEAR(m.cx(), 400.0, kEps);
  EXPECT_NEAR(m.FovX(), M_PI / 2, kEps);
  ExpectNear(m.PixelToRay(400, 400), {0, 0, 1});
  ExpectNear(m.PixelToRay(800, 400), Eigen::Vector3d(1, 0, 1).normalized());  // right edge 45°
  ExpectNear(m.PixelToRay(400, 0), Eigen::Vector3d(0, -1, 1).normalized());   // top edge: −y
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0, 800);
  for (int i = 0; i < 1000; ++i) {
    const double x = u(rng), y = u(rng);
    Eigen::Vector2d p;
    ASSERT_TRUE(m.Project(2.5 * m.PixelToRay(x, y), &p));
    EXPECT_NEAR(p.x(), x, 1e-9);
    EXPECT_NEAR(p.y(), y, 1e-9);
  }
  Eigen::Vector2d p;
  EXPECT_FALSE(m.Project({0, 0, -1}, &p));  // behind the camera
}

TEST(Pose, LevelPoseAxes) {
  const Pose p = LevelPose({1, 2, 1.5}, M_PI / 2);        // looking along world +y
  ExpectNear(p.DirectionToWorld({0, 0, 1}), {0, 1, 0});   // forward
  ExpectNear(p.DirectionToWorld({0, 1, 0}), {0, 0, -1});  // down
  ExpectNear(p.DirectionToWorld({1, 0, 0}), {1, 0, 0});   // right
  ExpectNear(p.ToCamera(p.ToWorld({0.3, -0.2, 4})), {0.3, -0.2, 4});
  ExpectNear(p.ToWorld({0, 0, 0}), {1, 2, 1.5});
  // The panorama's top row looks up in the world.
  const EquirectangularModel m(64, 32);
  ExpectNear(p.DirectionToWorld(m.PixelToRay(32, 0)), {0, 0, 1});
}

// OpenCV's plumb-bob lens by hand: k1 = 0.1 takes the normalised point (0.5, 0) to
// 0.5 (1 + 0.1 · 0.25) = 0.5125; p1 = 0.01 at (0.2, 0.3) adds 2 p1 x y = 0.0012 to x and
// p1 (r² + 2y²) = 0.0031 to y.
TEST(Pinhole, DistortionAsOpenCvWritesIt) {
  Distortion radial;
  radial.k1 = 0.1;
  EXPECT_NEAR(radial.Apply({0.5, 0}).x(), 0.5125, 1e-15);
  EXPECT_NEAR(radial.Apply({0.5, 0}).y(), 0.0, 1e-15);
  Distortion tangential;
  tangential.p1 = 0.01;
  const Eigen::Vector2d q = tangential.Apply({0.2, 0.3});
  EXPECT_NEAR(q.x(), 0.2 + 0.0012, 1e-15);
  EXPECT_NEAR(q.y(), 0.3 + 0.0031, 1e-15);
  EXPECT_FALSE(Distortion{}.Any());
  EXPECT_TRUE(tangential.Any());
}

// A ScanNet-like lens (k1 −0.28, k2 0.07, small tangential terms): every pixel's ray projects
// back onto the pixel, and the image's corner sees wider than the undistorted lens would.
TEST(Pinhole, DistortedPixelRayPixelRoundTrip) {
  const Distortion d{-0.28, 0.07, 0.0005, -0.0003, 0.0};
  const PinholeModel m(1296, 968, 1170, 1170, 648, 484, d);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(0, 1296), uy(0, 968);
  for (int i = 0; i < 2000; ++i) {
    const double x = ux(rng), y = uy(rng);
    Eigen::Vector2d back;
    ASSERT_TRUE(m.Project(3.0 * m.PixelToRay(x, y), &back));
    EXPECT_NEAR(back.x(), x, 1e-6);
    EXPECT_NEAR(back.y(), y, 1e-6);
  }
  const PinholeModel plain(1296, 968, 1170, 1170, 648, 484);
  const Eigen::Vector3d corner = m.PixelToRay(0, 0), plain_corner = plain.PixelToRay(0, 0);
  EXPECT_LT(corner.z(), plain_corner.z());        // barrel distortion: the corner looks further out
  ExpectNear(m.PixelToRay(648, 484), {0, 0, 1});  // the principal point is undistorted
}

TEST(Pinhole, CropMovesThePrincipalPointOnly) {
  const PinholeModel m(640, 480, 500, 510, 320, 240, Distortion{0.1, 0, 0, 0, 0});
  const PinholeModel tile = m.Crop(100, 50, 256, 256);
  EXPECT_EQ(tile.width(), 256);
  EXPECT_EQ(tile.height(), 256);
  EXPECT_DOUBLE_EQ(tile.cx(), 220);
  EXPECT_DOUBLE_EQ(tile.cy(), 190);
  // Tile pixel (x, y) is image pixel (x + 100, y + 50): the same ray.
  ExpectNear(tile.PixelToRay(10.5, 20.5), m.PixelToRay(110.5, 70.5));
}

TEST(CameraModel, DispatchesAndBoundsPinholePixels) {
  const CameraModel pano = EquirectangularModel(64, 32);
  const CameraModel pin = PinholeModel(64, 48, 32, 32, 32, 24);
  EXPECT_FALSE(pano.is_pinhole());
  EXPECT_TRUE(pin.is_pinhole());
  EXPECT_EQ(pin.height(), 48);
  Eigen::Vector2d px;
  EXPECT_TRUE(pin.RayToPixel({0, 0, 1}, &px));
  EXPECT_NEAR(px.x(), 32, 1e-12);
  EXPECT_FALSE(pin.RayToPixel({0, 0, -1}, &px));  // behind
  EXPECT_FALSE(pin.RayToPixel({10, 0, 1}, &px));  // beside the image
  EXPECT_TRUE(pano.RayToPixel({0, 0, -1}, &px));  // a panorama sees everything
}

}  // namespace
}  // namespace sg3d
