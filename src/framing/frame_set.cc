#include "framing/frame_set.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "util/error.h"

namespace sg3d {

std::string FrameSpec::Suffix() const {
  char buf[96];
  if (tile) {
    std::snprintf(buf, sizeof buf, "x%d_y%d_w%d_h%d", tile->x0, tile->y0, Width(), Height());
    return buf;
  }
  std::snprintf(buf, sizeof buf, "y%g_p%g_f%g", yaw_deg, pitch_deg, fov_deg);
  std::string s = buf;
  if (size != 800) s += "_s" + std::to_string(size);
  return s;
}

Eigen::Matrix3d FrameSpec::PanoFromFrame() const {
  if (tile) return Eigen::Matrix3d::Identity();
  const double yaw = yaw_deg * M_PI / 180.0, pitch = pitch_deg * M_PI / 180.0;
  // Camera y points down: R_x(θ) takes z to (0, −sin θ, cos θ), so positive pitch looks up.
  Eigen::Matrix3d rx;
  rx << 1, 0, 0, 0, std::cos(pitch), -std::sin(pitch), 0, std::sin(pitch), std::cos(pitch);
  Eigen::Matrix3d ry;
  ry << std::cos(yaw), 0, std::sin(yaw), 0, 1, 0, -std::sin(yaw), 0, std::cos(yaw);
  return ry * rx;
}

FrameSpec CropFrame(const Pose& pose, const Eigen::AlignedBox3d& box, int size) {
  // Directions in the panorama's frame (x right, y down, z forward).
  const Eigen::Vector3d centre = pose.ToCamera(box.center()).normalized();
  FrameSpec f;
  f.size = size;
  f.yaw_deg = std::atan2(centre.x(), centre.z()) * 180 / M_PI;
  f.pitch_deg = std::clamp(std::atan2(-centre.y(), std::hypot(centre.x(), centre.z())) * 180 / M_PI,
                           -89.0, 89.0);
  const Eigen::Matrix3d frame_from_pano = f.PanoFromFrame().transpose();
  double half = 0;  // degrees: the widest corner from the frame's axis
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d d =
        frame_from_pano *
        pose.ToCamera(box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
    if (d.z() <= 0) {
      half = 90;
      continue;
    }
    half = std::max({half, std::atan(std::abs(d.x() / d.z())) * 180 / M_PI,
                     std::atan(std::abs(d.y() / d.z())) * 180 / M_PI});
  }
  f.fov_deg = std::clamp(
      2 * std::atan(1.2 * std::tan(std::min(half, 74.0) * M_PI / 180)) * 180 / M_PI, 10.0, 150.0);
  return f;
}

std::optional<FrameSpec> ImageCropFrame(const Pose& pose, const PinholeModel& lens,
                                        const Eigen::AlignedBox3d& box) {
  Eigen::AlignedBox2d extent;  // pixels
  for (int k = 0; k < 8; ++k) {
    Eigen::Vector2d px;
    const Eigen::Vector3d p =
        pose.ToCamera(box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
    if (p.z() <= 0 || !lens.Project(p, &px)) {  // the box reaches behind the camera: all of it
      extent =
          Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(lens.width(), lens.height()));
      break;
    }
    extent.extend(px);
  }
  const Eigen::Vector2d c = extent.center(), half = 0.6 * extent.sizes();
  const int x0 = std::max(0, static_cast<int>(std::floor(c.x() - half.x())));
  const int y0 = std::max(0, static_cast<int>(std::floor(c.y() - half.y())));
  const int x1 = std::min(lens.width(), static_cast<int>(std::ceil(c.x() + half.x())));
  const int y1 = std::min(lens.height(), static_cast<int>(std::ceil(c.y() + half.y())));
  if (x1 - x0 < 8 || y1 - y0 < 8) return std::nullopt;
  FrameSpec f;
  f.tile = FrameSpec::Tile{x0, y0, lens.Crop(x0, y0, x1 - x0, y1 - y0)};
  f.size = x1 - x0;
  f.fov_deg = f.tile->model.FovX() * 180 / M_PI;
  return f;
}

std::vector<FrameSpec> ImageTiles(const PinholeModel& camera, const std::string& rule) {
  int side = 0;
  if (rule == "whole") {
    side = std::max(camera.width(), camera.height());
  } else if (rule.rfind("tiles:", 0) == 0) {
    try {
      size_t used = 0;
      side = std::stoi(rule.substr(6), &used);
      if (used != rule.size() - 6) side = 0;
    } catch (const std::exception&) {
      side = 0;
    }
    if (side < 32 || side > 8192) {
      Fail("--image-frames: tiles:S needs a side S of 32 to 8192 px, got '", rule.substr(6), "'");
    }
  } else {
    Fail("--image-frames: expected whole or tiles:S, got '", rule, "'");
  }
  // Starts of n tiles of `len` over `extent`, the first at 0 and the last at the end.
  auto starts = [](int extent, int len) {
    if (extent <= len) return std::vector<int>{0};
    const int n = (extent + len - 1) / len;
    std::vector<int> out;
    for (int i = 0; i < n; ++i) {
      out.push_back(static_cast<int>(std::lround(static_cast<double>(extent - len) * i / (n - 1))));
    }
    return out;
  };
  const int tw = std::min(side, camera.width()), th = std::min(side, camera.height());
  std::vector<FrameSpec> out;
  for (int y0 : starts(camera.height(), th)) {
    for (int x0 : starts(camera.width(), tw)) {
      FrameSpec f;
      f.tile = FrameSpec::Tile{x0, y0, camera.Crop(x0, y0, tw, th)};
      f.size = tw;
      f.fov_deg = f.tile->model.FovX() * 180 / M_PI;
      out.push_back(f);
    }
  }
  return out;
}

std::vector<FrameSpec> MakeFrameSet(const std::string& name) {
  std::vector<FrameSpec> out;
  if (name == "paper225") {
    for (double fov : {75.0, 90.0, 105.0}) {
      for (double pitch : {-15.0, 0.0, 15.0}) {
        for (int k = 0; k <= 24; ++k) out.push_back({-180.0 + 15.0 * k, pitch, fov, 800});
      }
    }
    return out;
  }
  if (name == "ring24") {  // the centernet detector's default (docs/FRAMING.md)
    for (double fov : {75.0, 105.0}) {
      for (int k = 0; k < 12; ++k) out.push_back({-180.0 + 30.0 * k, 0.0, fov, 800});
    }
    return out;
  }
  if (name == "cube6") {
    for (double yaw : {0.0, 90.0, 180.0, -90.0}) out.push_back({yaw, 0.0, 90.0, 800});
    out.push_back({0.0, 90.0, 90.0, 800});
    out.push_back({0.0, -90.0, 90.0, 800});
    return out;
  }
  if (name.find(':') == std::string::npos) {
    Fail("--frames: unknown frame set '", name,
         "' (expected paper225, ring24, cube6 or a list yaw:pitch:fov[:size],...)");
  }
  std::stringstream list(name);
  std::string item;
  while (std::getline(list, item, ',')) {
    FrameSpec f;
    int size = 800;
    char extra = 0;
    const int n = std::sscanf(item.c_str(), "%lf:%lf:%lf:%d%c", &f.yaw_deg, &f.pitch_deg,
                              &f.fov_deg, &size, &extra);
    if (n != 3 && n != 4) {
      Fail("--frames: '", item, "' is not yaw:pitch:fov[:size] (degrees, pixels)");
    }
    f.size = size;
    // NaN and infinities fail every comparison below (nan or inf yaws reached the ray caster).
    if (!(std::abs(f.yaw_deg) <= 360)) {
      Fail("--frames: '", item, "': yaw must be a finite angle in [-360, 360] degrees");
    }
    if (!(f.fov_deg > 1 && f.fov_deg < 170))
      Fail("--frames: '", item, "': FoV must be in (1, 170)");
    if (!(std::abs(f.pitch_deg) <= 90)) {
      Fail("--frames: '", item, "': pitch must be in [-90, 90]");
    }
    if (f.size < 16 || f.size > 4096) Fail("--frames: '", item, "': size must be 16..4096");
    out.push_back(f);
  }
  for (size_t i = 0; i < out.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (out[i].Suffix() == out[j].Suffix()) Fail("--frames: frame ", out[i].Suffix(), " twice");
    }
  }
  return out;
}

}  // namespace sg3d
