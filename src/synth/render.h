// Renders the synthetic building's panoramas and pinhole frames with Embree: Lambert shading
// from one point light per room, per-material colour and procedural texture, one mirror
// bounce. Internal to synth/.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/camera.h"
#include "raycast/raycast_scene.h"
#include "synth/building.h"

namespace sg3d::synth {

struct ImageRender {
  int width = 0, height = 0;
  std::vector<uint8_t> bgr;         // row-major, 3 bytes per pixel (OpenCV order)
  std::vector<uint32_t> instances;  // row-major; FaceTag::object of the first hit, 0 for none
  // Pinhole models only: row-major, metres along the camera's z axis to the first hit (what a
  // depth sensor registered to the colour camera reports), 0 where the ray meets nothing.
  std::vector<float> depth;
};

// `scene` must be built from building.builder.mesh(). `model`: a panorama's or a pinhole
// frame's.
ImageRender RenderImage(const Building& building, const RaycastScene& scene,
                        const Pose& world_from_camera, const CameraModel& model);

}  // namespace sg3d::synth
