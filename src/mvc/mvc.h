// Multi-view consistency (paper §4; docs/MVC.md): panorama instances are voted onto the mesh
// faces each panorama sees, made consistent across views, split into 3D objects and projected
// back, so that 2D and 3D labels agree.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "util/rle.h"

namespace sg3d {

struct MvcOptions {
  // "full": weighted votes (1 / camera-to-face-centre distance), two rounds (the paper);
  // "none": per-face simple majority of the panorama labels, one round (the paper's
  // "+ Pano Projection" baseline).
  std::string mode = "full";
  double weld_tolerance_m = 1e-3;    // vertices closer than this are one vertex
  double bridge_gap_m = 0.06;        // faces of one label closer than this are connected
  double min_object_area_m2 = 0.01;  // smaller 3D components are dropped (leaks, noise)

  void Check() const;
  std::string ToJson() const;
};

// One panorama as the stage sees it: its registered pose and size, and its instances.
struct MvcInstance {
  std::string cls;
  double score = 0;
  Rle mask;
};
struct MvcPanorama {
  Pose world_from_camera;
  int width = 0, height = 0;
  std::vector<MvcInstance> instances;
};

struct MvcObject {
  std::string cls;
  double score = 0;
  std::vector<uint32_t> faces;
};

struct MvcResult {
  std::vector<MvcObject> objects;
  // Per panorama, back-projected: one mask per object visible in it (object index, mask).
  std::vector<std::vector<std::pair<int, Rle>>> projected;
};

MvcResult MultiViewConsistency(const Mesh& mesh, const std::vector<MvcPanorama>& panoramas,
                               const MvcOptions& options);

}  // namespace sg3d
