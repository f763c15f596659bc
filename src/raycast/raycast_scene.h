// Ray casting against a triangle mesh (Embree behind a pImpl; docs/CONVENTIONS.md).
//
// The BVH is built once in the constructor; queries are const and thread-safe, take batches
// of rays and fill plain arrays. Batches are traced as packets of 16 on all cores.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "geometry/camera.h"
#include "geometry/mesh.h"

namespace sg3d {

inline constexpr uint32_t kInvalidFace = std::numeric_limits<uint32_t>::max();

// A ray in the world frame (metres); hits are searched for t in [tnear, tfar].
struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();  // need not be unit; t scales with it
  float tnear = 0.0f;
  float tfar = std::numeric_limits<float>::infinity();
};

// face == kInvalidFace marks a miss (t is then +inf). u, v: barycentric coordinates of the
// hit on the face (point = (1 − u − v) a + u b + v c).
struct RayHit {
  float t = std::numeric_limits<float>::infinity();
  uint32_t face = kInvalidFace;
  float u = 0.0f, v = 0.0f;
};

class RaycastScene {
 public:
  // Copies the geometry. Throws sg3d::Error if Embree cannot build the scene.
  explicit RaycastScene(const Mesh& mesh);
  RaycastScene(const std::vector<float>& vertices, const std::vector<uint32_t>& faces);
  ~RaycastScene();
  RaycastScene(const RaycastScene&) = delete;
  RaycastScene& operator=(const RaycastScene&) = delete;

  size_t NumFaces() const;

  // First hit of each ray; `hits` has room for n entries.
  void FirstHits(const Ray* rays, size_t n, RayHit* hits) const;
  std::vector<RayHit> FirstHits(const std::vector<Ray>& rays) const;

  // First hit of the ray through every pixel centre of an image taken from `world_from_camera`,
  // row-major into `hits` (width × height entries). Rays are unit, so t is the distance; they
  // are generated in 4 × 4 tiles straight into packets and traced as coherent packets, the
  // fastest way through Embree (36 ms for 2048 × 1024 at 850 k triangles, 2 threads).
  // A distorted pinhole lens costs one undistortion per pixel first (a table of directions).
  void FirstHitsImage(const Pose& world_from_camera, const CameraModel& model, RayHit* hits) const;
  // Per pixel (row-major) of an image cast from the pose: 1 + face_label[face]
  // of the face its ray hits; 0 where it hits nothing or a face labelled below 0. The label
  // image EncodeLabels turns into one mask per label (back-projection of objects).
  std::vector<uint32_t> LabelImage(const Pose& world_from_camera, const CameraModel& model,
                                   const std::vector<int>& face_label) const;

  // Every hit along each ray, sorted by t, one entry per face. Ray i's hits are
  // hits[offsets[i] .. offsets[i+1]); offsets has n + 1 entries.
  void AllHits(const Ray* rays, size_t n, std::vector<uint32_t>* offsets,
               std::vector<RayHit>* hits) const;

  // Every hit of the ray through every pixel centre (unit rays: t is the distance), pixels
  // row-major as in AllHits. The rays are traced in 4 × 4 tiles as coherent packets.
  void AllHitsImage(const Pose& world_from_camera, const CameraModel& model,
                    std::vector<uint32_t>* offsets, std::vector<RayHit>* hits) const;

  // Ray generators: one ray per pixel centre, row-major, from the camera's position.
  static std::vector<Ray> PanoramaRays(const Pose& world_from_camera,
                                       const EquirectangularModel& model);
  static std::vector<Ray> PinholeRays(const Pose& world_from_camera, const PinholeModel& model);

 private:
  void CollectAllHits(const Ray* rays, size_t n, bool coherent, std::vector<uint32_t>* offsets,
                      std::vector<RayHit>* hits) const;
  template <typename Directions>
  void TiledAllHits(const Pose& pose, int width, int height, const Directions& dirs,
                    std::vector<uint32_t>* offsets, std::vector<RayHit>* hits) const;
  template <typename Directions>
  void TiledFirstHits(const Pose& pose, int width, int height, const Directions& dirs,
                      RayHit* hits) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sg3d
