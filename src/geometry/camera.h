// Camera models and poses, in the conventions of docs/CONVENTIONS.md.
//
// Camera frame (OpenCV): x right, y down, z forward. Poses are world_from_camera.
// Continuous pixel coordinates: pixel (u, v) covers [u, u+1) × [v, v+1), so its centre is
// (u + ½, v + ½). Pinhole cx, cy are in these coordinates (a centred principal point of a
// W × H image is (W/2, H/2); add ½ to OpenCV's integer-centred cx, cy).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sg3d {

// world_from_camera: p_world = rotation * p_camera + position.
struct Pose {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();

  Eigen::Vector3d ToWorld(const Eigen::Vector3d& p_camera) const {
    return rotation * p_camera + position;
  }
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& p_world) const {
    return rotation.conjugate() * (p_world - position);
  }
  Eigen::Vector3d DirectionToWorld(const Eigen::Vector3d& d_camera) const {
    return rotation * d_camera;
  }
  Eigen::Vector3d DirectionToCamera(const Eigen::Vector3d& d_world) const {
    return rotation.conjugate() * d_world;
  }
};

// A pose whose camera sits at `position` and looks horizontally at compass angle `yaw_rad`
// (0: along world +x, π/2: along +y), with camera y pointing down along world −z.
Pose LevelPose(const Eigen::Vector3d& position, double yaw_rad);

// Equirectangular panorama, width = 2 × height. Longitude φ = 2πx/W − π (positive to the
// right), latitude ϑ = π/2 − πy/H (positive up), direction (cos ϑ sin φ, −sin ϑ, cos ϑ cos φ):
// the centre column looks along +z, the top row along −y.
class EquirectangularModel {
 public:
  EquirectangularModel(int width, int height) : width_(width), height_(height) {}
  int width() const { return width_; }
  int height() const { return height_; }

  // Unit ray in the camera frame through continuous pixel coordinates (x, y).
  Eigen::Vector3d PixelToRay(double x, double y) const;
  // Continuous pixel coordinates of a direction (need not be unit, must be non-zero).
  // x in [0, W), y in [0, H].
  Eigen::Vector2d RayToPixel(const Eigen::Vector3d& d) const;

 private:
  int width_, height_;
};

// OpenCV's lens distortion (the plumb-bob model, k1 k2 p1 p2 k3): a normalised point (x, y) =
// (X/Z, Y/Z) is imaged at x·(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²), and
// y·(…) + p1 (r² + 2y²) + 2 p2 x y, r² = x² + y². All zero: none.
struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool Any() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
  // The distorted normalised point of an undistorted one.
  Eigen::Vector2d Apply(const Eigen::Vector2d& p) const;
  // Its inverse, by OpenCV's fixed-point iteration (cv::undistortPoints), run to 1e-12 or 50
  // steps: exact to rounding within the lens's monotonic range.
  Eigen::Vector2d Remove(const Eigen::Vector2d& q) const;
};

class PinholeModel {
 public:
  PinholeModel(int width, int height, double fx, double fy, double cx, double cy,
               const Distortion& distortion = {})
      : width_(width),
        height_(height),
        fx_(fx),
        fy_(fy),
        cx_(cx),
        cy_(cy),
        distortion_(distortion) {}
  // Square image with horizontal = vertical field of view `fov_rad` and a centred principal
  // point: f = (S/2) / tan(fov/2).
  static PinholeModel FromFov(int size, double fov_rad);

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  const Distortion& distortion() const { return distortion_; }
  double FovX() const;  // radians, of the undistorted image
  double FovY() const;
  // The model of the sub-image [x0, x0 + width) × [y0, y0 + height) of this one's image: the
  // same lens, its principal point moved.
  PinholeModel Crop(int x0, int y0, int width, int height) const;

  Eigen::Vector3d PixelToRay(double x, double y) const;  // unit, camera frame
  // False when the point is not in front of the camera (z ≤ 0). Does not check the bounds.
  bool Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const;

 private:
  int width_, height_;
  double fx_, fy_, cx_, cy_;
  Distortion distortion_;
};

// The model of a stored camera, whichever projection it has: what the pipeline's stages cast
// and project through, so that a panorama and a posed pinhole image take the same code.
class CameraModel {
 public:
  CameraModel(const EquirectangularModel& m)
      : pinhole_(false), equirect_(m), pin_(0, 0, 1, 1, 0, 0) {}                    // NOLINT
  CameraModel(const PinholeModel& m) : pinhole_(true), equirect_(0, 0), pin_(m) {}  // NOLINT
  bool is_pinhole() const { return pinhole_; }
  const PinholeModel& pinhole() const { return pin_; }
  const EquirectangularModel& equirectangular() const { return equirect_; }
  int width() const { return pinhole_ ? pin_.width() : equirect_.width(); }
  int height() const { return pinhole_ ? pin_.height() : equirect_.height(); }
  Eigen::Vector3d PixelToRay(double x, double y) const {
    return pinhole_ ? pin_.PixelToRay(x, y) : equirect_.PixelToRay(x, y);
  }
  // Continuous pixel coordinates of a camera-frame direction; false behind a pinhole camera or
  // outside its image.
  bool RayToPixel(const Eigen::Vector3d& d, Eigen::Vector2d* pixel) const;

 private:
  bool pinhole_;
  EquirectangularModel equirect_;
  PinholeModel pin_;
};

}  // namespace sg3d
