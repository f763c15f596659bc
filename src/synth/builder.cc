#include "synth/builder.h"

#include <algorithm>
#include <cmath>

namespace sg3d::synth {

Eigen::Vector3d Placement::Rotate(const Eigen::Vector3d& d) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * d.x() - s * d.y(), s * d.x() + c * d.y(), d.z()};
}

Eigen::Vector3d Placement::Apply(const Eigen::Vector3d& p) const { return Rotate(p) + translation; }

uint16_t Builder::AddMaterial(const Material& m) {
  materials_.push_back(m);
  return static_cast<uint16_t>(materials_.size() - 1);
}

uint32_t Builder::AddVertex(const Eigen::Vector3d& p) {
  mesh_.vertices.push_back(static_cast<float>(p.x()));
  mesh_.vertices.push_back(static_cast<float>(p.y()));
  mesh_.vertices.push_back(static_cast<float>(p.z()));
  return static_cast<uint32_t>(mesh_.NumVertices() - 1);
}

void Builder::AddTriangle(uint32_t a, uint32_t b, uint32_t c) {
  mesh_.faces.insert(mesh_.faces.end(), {a, b, c});
  tags_.push_back(tag_);
}

void Builder::AddQuad(const Eigen::Vector3d& o, const Eigen::Vector3d& a,
                      const Eigen::Vector3d& b) {
  const int nu = std::max(1, static_cast<int>(std::ceil(a.norm() / max_edge_ - 1e-9)));
  const int nv = std::max(1, static_cast<int>(std::ceil(b.norm() / max_edge_ - 1e-9)));
  const uint32_t base = static_cast<uint32_t>(mesh_.NumVertices());
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) AddVertex(o + a * (double(i) / nu) + b * (double(j) / nv));
  }
  auto vid = [&](int i, int j) { return base + static_cast<uint32_t>(j * (nu + 1) + i); };
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      if (fragmentation_ > 0 && random_->Chance(fragmentation_)) {
        // A detached patch: its own vertices, at first in place, so that the rendered world
        // stays seamless; ShrinkDetachedPatches opens the gap in the scanned mesh.
        auto corner = [&](int di, int dj) {
          return AddVertex(o + a * (double(i + di) / nu) + b * (double(j + dj) / nv));
        };
        const uint32_t p00 = corner(0, 0), p10 = corner(1, 0), p11 = corner(1, 1),
                       p01 = corner(0, 1);
        AddTriangle(p00, p10, p11);
        AddTriangle(p00, p11, p01);
        detached_.push_back({p00, p10, p11, p01});
        continue;
      }
      AddTriangle(vid(i, j), vid(i + 1, j), vid(i + 1, j + 1));
      AddTriangle(vid(i, j), vid(i + 1, j + 1), vid(i, j + 1));
    }
  }
}

void Builder::ShrinkDetachedPatches(double factor, Mesh* mesh) const {
  for (const auto& patch : detached_) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (uint32_t v : patch) c += mesh->Vertex(v) / 4.0;
    for (uint32_t v : patch) {
      const Eigen::Vector3d p = c + factor * (mesh->Vertex(v) - c);
      for (int k = 0; k < 3; ++k) mesh->vertices[3 * v + k] = static_cast<float>(p[k]);
    }
  }
}

void Builder::AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Placement& place) {
  const Eigen::Vector3d d = hi - lo;
  const Eigen::Vector3d ex = place.Rotate({d.x(), 0, 0}), ey = place.Rotate({0, d.y(), 0}),
                        ez = place.Rotate({0, 0, d.z()});
  const Eigen::Vector3d o = place.Apply(lo), h = place.Apply(hi);
  // Each side as o + s a + t b with a × b pointing out of the box.
  AddQuad(o, ey, ex);    // bottom, −z
  AddQuad(h, -ex, -ey);  // top, +z
  AddQuad(o, ex, ez);    // −y
  AddQuad(h, -ez, -ex);  // +y
  AddQuad(o, ez, ey);    // −x
  AddQuad(h, -ey, -ez);  // +x
}

void Builder::AddCylinder(const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double radius,
                          double length, const Placement& place, int segments) {
  const Eigen::Vector3d w = axis.normalized();
  const Eigen::Vector3d helper =
      std::abs(w.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = w.cross(helper).normalized(), v = w.cross(u);
  const int rings = std::max(1, static_cast<int>(std::ceil(length / max_edge_)));
  const uint32_t base_id = static_cast<uint32_t>(mesh_.NumVertices());
  for (int r = 0; r <= rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const double a = 2.0 * M_PI * s / segments;
      const Eigen::Vector3d p =
          base + w * (length * r / rings) + radius * (std::cos(a) * u + std::sin(a) * v);
      AddVertex(place.Apply(p));
    }
  }
  auto vid = [&](int r, int s) {
    return base_id + static_cast<uint32_t>(r * segments + (s % segments));
  };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      AddTriangle(vid(r, s), vid(r, s + 1), vid(r + 1, s + 1));
      AddTriangle(vid(r, s), vid(r + 1, s + 1), vid(r + 1, s));
    }
  }
  const uint32_t c0 = AddVertex(place.Apply(base));
  const uint32_t c1 = AddVertex(place.Apply(base + w * length));
  for (int s = 0; s < segments; ++s) {
    AddTriangle(c0, vid(0, s + 1), vid(0, s));
    AddTriangle(c1, vid(rings, s), vid(rings, s + 1));
  }
}

void Builder::AddEllipsoid(const Eigen::Vector3d& center, const Eigen::Vector3d& radii,
                           const Placement& place, int segments) {
  const int rings = segments / 2;
  const uint32_t base = static_cast<uint32_t>(mesh_.NumVertices());
  for (int r = 0; r <= rings; ++r) {
    const double lat = M_PI * r / rings - M_PI / 2;
    for (int s = 0; s < segments; ++s) {
      const double lon = 2.0 * M_PI * s / segments;
      const Eigen::Vector3d p = center + Eigen::Vector3d(radii.x() * std::cos(lat) * std::cos(lon),
                                                         radii.y() * std::cos(lat) * std::sin(lon),
                                                         radii.z() * std::sin(lat));
      AddVertex(place.Apply(p));
    }
  }
  auto vid = [&](int r, int s) {
    return base + static_cast<uint32_t>(r * segments + (s % segments));
  };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      if (r > 0) AddTriangle(vid(r, s), vid(r, s + 1), vid(r + 1, s + 1));
      if (r < rings - 1) AddTriangle(vid(r, s), vid(r + 1, s + 1), vid(r + 1, s));
    }
  }
}

}  // namespace sg3d::synth
