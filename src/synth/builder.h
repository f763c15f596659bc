// Accumulates the synthetic building's triangles, each tagged with what it belongs to
// (object, room, material, kind), from primitives tessellated to a maximum edge length.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "geometry/mesh.h"
#include "geometry/structure.h"
#include "util/random.h"

namespace sg3d::synth {

enum class SurfaceKind : uint8_t { kStructure, kObject, kFurniture, kMirror, kPicture };

enum class Texture : uint8_t { kPlain, kWood, kTiles, kFabric, kNoise, kScreen, kPicture, kLeaves };

struct Material {
  Eigen::Vector3f rgb;  // albedo, 0..1
  Texture texture = Texture::kPlain;
  float scale = 1.0f;  // texture period, m
  // kPicture only: the painted rectangle origin + s u + t v, s, t in [0, 1], world m.
  Eigen::Vector3d picture_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d picture_u = Eigen::Vector3d::Zero();
  Eigen::Vector3d picture_v = Eigen::Vector3d::Zero();
};

struct FaceTag {
  uint32_t object = 0;    // 1-based index of the ground-truth object, 0 for none
  uint32_t room = 0;      // 1-based index of the room
  uint16_t material = 0;  // index into Builder::materials
  SurfaceKind kind = SurfaceKind::kStructure;
  StructureClass structure = StructureClass::kNone;  // of kStructure: wall, floor, ceiling
};

// Rigid placement of a primitive: p_world = Rz(yaw) p_local + translation.
struct Placement {
  double yaw = 0.0;  // radians about +z
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const;
  Eigen::Vector3d Rotate(const Eigen::Vector3d& d) const;
};

class Builder {
 public:
  Builder(Random* random, double max_edge, double fragmentation)
      : random_(random), max_edge_(max_edge), fragmentation_(fragmentation) {}

  uint16_t AddMaterial(const Material& m);
  void SetTag(const FaceTag& tag) { tag_ = tag; }
  const FaceTag& tag() const { return tag_; }
  // Tessellation edge for the next primitives (m).
  void SetMaxEdge(double max_edge) { max_edge_ = max_edge; }

  // Parallelogram o + s a + t b, s, t in [0, 1]; its front faces along a × b.
  void AddQuad(const Eigen::Vector3d& o, const Eigen::Vector3d& a, const Eigen::Vector3d& b);
  // Axis-aligned box [lo, hi] in the local frame, outward-facing, then placed.
  void AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Placement& place = {});
  // Closed cylinder: base centre, unit axis, radius, length, placed.
  void AddCylinder(const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double radius,
                   double length, const Placement& place = {}, int segments = 20);
  // Ellipsoid with the given centre and radii, placed.
  void AddEllipsoid(const Eigen::Vector3d& center, const Eigen::Vector3d& radii,
                    const Placement& place = {}, int segments = 16);

  // Moves each detached patch's vertices towards its centre (factor < 1), leaving the thin
  // gaps scanned meshes have between fragments. `mesh` has this builder's vertex layout.
  void ShrinkDetachedPatches(double factor, Mesh* mesh) const;

  const Mesh& mesh() const { return mesh_; }
  const std::vector<FaceTag>& tags() const { return tags_; }
  const std::vector<Material>& materials() const { return materials_; }

 private:
  uint32_t AddVertex(const Eigen::Vector3d& p);
  void AddTriangle(uint32_t a, uint32_t b, uint32_t c);

  Random* random_;
  double max_edge_;
  double fragmentation_;
  FaceTag tag_;
  Mesh mesh_;
  std::vector<FaceTag> tags_;
  std::vector<Material> materials_;
  std::vector<std::array<uint32_t, 4>> detached_;  // vertex ids of detached patches
};

}  // namespace sg3d::synth
