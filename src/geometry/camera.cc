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

Eigen::Vector2d Distortion::Apply(const Eigen::Vector2d& p) const {
  const double x = p.x(), y = p.y(), r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d Distortion::Remove(const Eigen::Vector2d& q) const {
  Eigen::Vector2d p = q;
  for (int i = 0; i < 50; ++i) {
    const double x = p.x(), y = p.y(), r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const Eigen::Vector2d tangential(2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                                     p1 * (r2 + 2 * y * y) + 2 * p2 * x * y);
    const Eigen::Vector2d next = (q - tangential) / radial;
    const double step = (next - p).squaredNorm();
    p = next;
    if (step < 1e-24) break;
  }
  return p;
}

PinholeModel PinholeModel::Crop(int x0, int y0, int width, int height) const {
  return PinholeModel(width, height, fx_, fy_, cx_ - x0, cy_ - y0, distortion_);
}

Eigen::Vector3d PinholeModel::PixelToRay(double x, double y) const {
  Eigen::Vector2d n((x - cx_) / fx_, (y - cy_) / fy_);
  if (distortion_.Any()) n = distortion_.Remove(n);
  return Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
}

bool PinholeModel::Project(const Eigen::Vector3d& p, Eigen::Vector2d* pixel) const {
  if (p.z() <= 0) return false;
  Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
  if (distortion_.Any()) n = distortion_.Apply(n);
  *pixel = {fx_ * n.x() + cx_, fy_ * n.y() + cy_};
  return true;
}

bool CameraModel::RayToPixel(const Eigen::Vector3d& d, Eigen::Vector2d* pixel) const {
  if (!pinhole_) {
    *pixel = equirect_.RayToPixel(d);
    return true;
  }
  return pin_.Project(d, pixel) && pixel->x() >= 0 && pixel->y() >= 0 &&
         pixel->x() < pin_.width() && pixel->y() < pin_.height();
}

}  // namespace sg3d
