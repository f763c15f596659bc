#include "geometry/mesh.h"

#include <cmath>
#include <limits>
#include <unordered_map>

#include "util/error.h"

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

std::vector<uint32_t> Mesh::WeldedVertices(double tolerance) const {
  SG3D_CHECK(tolerance > 0, "weld tolerance must be > 0");
  const size_t nv = NumVertices();
  std::vector<uint32_t> rep(nv);
  auto cell_of = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / tolerance)),
                           static_cast<int>(std::floor(p.y() / tolerance)),
                           static_cast<int>(std::floor(p.z() / tolerance)));
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (static_cast<int64_t>(c.x()) * 73856093) ^ (static_cast<int64_t>(c.y()) * 19349663) ^
           (static_cast<int64_t>(c.z()) * 83492791);
  };
  // cell → the last representative in it; next[r]: the representative before r in r's cell.
  std::unordered_map<int64_t, uint32_t> head;
  head.reserve(nv);
  constexpr uint32_t kEnd = 0xFFFFFFFFu;
  std::vector<uint32_t> next(nv, kEnd);
  const double tol2 = tolerance * tolerance;
  for (uint32_t v = 0; v < nv; ++v) {
    const Eigen::Vector3d p = Vertex(v);
    const Eigen::Vector3i c = cell_of(p);
    rep[v] = v;
    for (int dx = -1; dx <= 1 && rep[v] == v; ++dx) {
      for (int dy = -1; dy <= 1 && rep[v] == v; ++dy) {
        for (int dz = -1; dz <= 1 && rep[v] == v; ++dz) {
          auto it = head.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == head.end()) continue;
          for (uint32_t r = it->second; r != kEnd; r = next[r]) {
            if ((Vertex(r) - p).squaredNorm() <= tol2) {
              rep[v] = r;
              break;
            }
          }
        }
      }
    }
    if (rep[v] == v) {
      auto [it, added] = head.try_emplace(key(c), v);
      if (!added) {
        next[v] = it->second;
        it->second = v;
      }
    }
  }
  return rep;
}

}  // namespace sg3d
