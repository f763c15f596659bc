// A triangle mesh in the world frame (metres), as read from a scan and stored in `mesh`.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace sg3d {

struct Mesh {
  std::vector<float> vertices;         // x, y, z per vertex
  std::vector<uint32_t> faces;         // three vertex indices per triangle
  std::vector<uint8_t> vertex_colors;  // r, g, b per vertex, or empty
  // Extra per-face properties a reader found (PLY face_material, face_segment, ...), one value
  // per output triangle (polygons are fanned; each fan triangle repeats its polygon's values).
  std::map<std::string, std::vector<double>> face_properties;

  size_t NumVertices() const { return vertices.size() / 3; }
  size_t NumFaces() const { return faces.size() / 3; }

  Eigen::Vector3d Vertex(size_t i) const {
    return {vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]};
  }
  Eigen::Vector3d FaceVertex(size_t f, int k) const { return Vertex(faces[3 * f + k]); }
  // Unnormalised normal (b − a) × (c − a): its norm is twice the face's area.
  Eigen::Vector3d FaceCross(size_t f) const;
  double FaceArea(size_t f) const { return 0.5 * FaceCross(f).norm(); }
  // Unit normal; zero for a degenerate face.
  Eigen::Vector3d FaceNormal(size_t f) const;
  // Horizontal and facing up (unit normal n_z > 0.9): floors, table tops.
  bool FaceUp(size_t f) const { return FaceNormal(f).z() > 0.9; }
  Eigen::Vector3d FaceCentroid(size_t f) const;

  // Appends `other`, shifting its indices. Face properties are dropped.
  void Append(const Mesh& other);
  // Axis-aligned box of the faces' vertices and their summed area (m²): an object's or a
  // room's extent. The box is empty for no faces.
  struct Extent {
    Eigen::AlignedBox3d box;
    double area = 0;
  };
  Extent FaceSetExtent(const std::vector<uint32_t>& face_ids) const;
  // Axis-aligned bounds of all vertices; false for an empty mesh.
  bool Bounds(Eigen::Vector3d* lo, Eigen::Vector3d* hi) const;
  // Per vertex, the vertex it is welded to: the first vertex (in index order) within
  // `tolerance` metres that is its own representative, or itself. Bounded and not transitive:
  // a weld spans at most `tolerance` (chaining vertices 9 mm apart welded a scanned ceiling
  // into one vertex of 122 k faces), and it costs linear time through a grid of cells of
  // `tolerance`.
  std::vector<uint32_t> WeldedVertices(double tolerance) const;
};

}  // namespace sg3d
