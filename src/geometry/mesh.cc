#include "geometry/mesh.h"

#include <limits>

namespace sg3d {

Eigen::Vector3d Mesh::FaceCross(size_t f) const {
  const Eigen::Vector3d a = FaceVertex(f, 0), b = FaceVertex(f, 1), c = FaceVertex(f, 2);
  return (b - a).cross(c - a);
}

Eigen::Vector3d Mesh::FaceNormal(size_t f) const {
  const Eigen::Vector3d n = FaceCross(f);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

Eigen::Vector3d Mesh::FaceCentroid(size_t f) const {
  return (FaceVertex(f, 0) + FaceVertex(f, 1) + FaceVertex(f, 2)) / 3.0;
}

void Mesh::Append(const Mesh& other) {
  const auto base = static_cast<uint32_t>(NumVertices());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  if (!vertex_colors.empty() || !other.vertex_colors.empty()) {
    vertex_colors.resize(3 * (NumVertices() - other.NumVertices()), 200);
    if (other.vertex_colors.empty()) {
      vertex_colors.resize(3 * NumVertices(), 200);
    } else {
      vertex_colors.insert(vertex_colors.end(), other.vertex_colors.begin(),
                           other.vertex_colors.end());
    }
  }
  faces.reserve(faces.size() + other.faces.size());
  for (uint32_t i : other.faces) faces.push_back(base + i);
  face_properties.clear();
}

Mesh::Extent Mesh::FaceSetExtent(const std::vector<uint32_t>& face_ids) const {
  Extent e;
  for (uint32_t f : face_ids) {
    for (int k = 0; k < 3; ++k) e.box.extend(FaceVertex(f, k));
    e.area += FaceArea(f);
  }
  return e;
}

bool Mesh::Bounds(Eigen::Vector3d* lo, Eigen::Vector3d* hi) const {
  if (vertices.empty()) return false;
  lo->setConstant(std::numeric_limits<double>::infinity());
  hi->setConstant(-std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < NumVertices(); ++i) {
    *lo = lo->cwiseMin(Vertex(i));
    *hi = hi->cwiseMax(Vertex(i));
  }
  return true;
}

}  // namespace sg3d
