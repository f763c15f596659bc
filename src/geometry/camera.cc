#include "geometry/camera.h"

#include <cmath>

namespace sg3d {

Pose LevelPose(const Eigen::Vector3d& position, double yaw_rad) {
  // Camera z (forward) = (cos yaw, sin yaw, 0); camera y (down) = −world z;
  // camera x (right) = y × z.
  Eigen::Vector3d z(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  Eigen::Vector3d y(0.0, 0.0, -1.0);
  Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  Pose pose;
  pose.rotation = Eigen::Quaterniond(r).normalized();
  pose.position = position;
  return pose;
}

Eigen::Vector3d EquirectangularModel::PixelToRay(double x, double y) const {
  const double lon = 2.0 * M_PI * x / width_ - M_PI;
  const double lat = M_PI / 2.0 - M_PI * y / height_;
  return {std::cos(lat) * std::sin(lon), -std::sin(lat), std::cos(lat) * std::cos(lon)};
}

Eigen::Vector2d EquirectangularModel::RayToPixel(const Eigen::Vector3d& d) const {
  const double lon = std::atan2(d.x(), d.z());
  const double lat = std::atan2(-d.y(), std::hypot(d.x(), d.z()));
  double x = (lon + M_PI) * width_ / (2.0 * M_PI);
  if (x >= width_) x -= width_;
  const double y = (M_PI / 2.0 - lat) * height_ / M_PI;
  return {x, y};
}

PinholeModel PinholeModel::FromFov(int size, double fov_rad) {
  const double f = (size / 2.0) / std::tan(fov_rad / 2.0);
  return PinholeModel(size, size, f, f, size / 2.0, size / 2.0);
}

double PinholeModel::FovX() const { return std::atan(cx_ / fx_) + std::atan((width_ - cx_) / fx_); }
double PinholeModel::FovY() const {
  return std::atan(cy_ / fy_) + std::atan((height_ - cy_) / fy_);
}

Eigen::Vector3d PinholeModel::PixelToRay(double x, double y) const {
  return Eigen::Vector3d((x - cx_) / fx_, (y - cy_) / fy_, 1.0).normalized();
}

bool PinholeModel::Project(const Eigen::Vector3d& p, Eigen::Vector2d* pixel) const {
  if (p.z() <= 0) return false;
  *pixel = {fx_ * p.x() / p.z() + cx_, fy_ * p.y() / p.z() + cy_};
  return true;
}

}  // namespace sg3d
