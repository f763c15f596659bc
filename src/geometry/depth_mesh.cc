#include "geometry/depth_mesh.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace sg3d {

Mesh MeshFromDepthPanorama(const std::vector<float>& depth, const EquirectangularModel& model,
                           const Pose& world_from_camera, const DepthMeshOptions& options,
                           std::vector<uint32_t>* vertex_pixel) {
  const int w = model.width(), h = model.height();
  SG3D_CHECK(depth.size() == static_cast<size_t>(w) * h, "depth image of another size");
  SG3D_CHECK(options.max_jump > 0, "max_jump must be > 0");
  constexpr uint32_t kNone = kNoPixel;
  Mesh mesh;
  if (vertex_pixel) vertex_pixel->clear();
  std::vector<uint32_t> index(depth.size(), kNone);
  const Eigen::Matrix3d r = world_from_camera.rotation.toRotationMatrix();
  auto add_vertex = [&](const Eigen::Vector3d& p) {
    mesh.vertices.push_back(static_cast<float>(p.x()));
    mesh.vertices.push_back(static_cast<float>(p.y()));
    mesh.vertices.push_back(static_cast<float>(p.z()));
    return static_cast<uint32_t>(mesh.NumVertices() - 1);
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float d = depth[static_cast<size_t>(y) * w + x];
      if (!(std::isfinite(d) && d > 0)) continue;
      const Eigen::Vector3d ray = r * model.PixelToRay(x + 0.5, y + 0.5);
      index[static_cast<size_t>(y) * w + x] = add_vertex(world_from_camera.position + d * ray);
      if (vertex_pixel) vertex_pixel->push_back(static_cast<uint32_t>(y) * w + x);
    }
  }
  auto at = [&](int x, int y) { return static_cast<size_t>(y) * w + ((x % w) + w) % w; };
  auto agree = [&](std::initializer_list<size_t> pixels) {
    float lo = INFINITY, hi = 0;
    for (size_t p : pixels) {
      if (index[p] == kNone) return false;
      lo = std::min(lo, depth[p]);
      hi = std::max(hi, depth[p]);
    }
    return hi - lo <= options.max_jump * lo;
  };
  const Eigen::Vector3f eye = world_from_camera.position.cast<float>();
  auto vertex = [&](uint32_t v) {
    return Eigen::Vector3f(mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]);
  };
  auto add_face = [&](size_t a, size_t b, size_t c) {
    const Eigen::Vector3f pa = vertex(index[a]), pb = vertex(index[b]), pc = vertex(index[c]);
    const Eigen::Vector3f n = (pb - pa).cross(pc - pa), ray = (pa + pb + pc) / 3.0f - eye;
    const float norms = n.norm() * ray.norm();
    if (!(norms > 0) || std::abs(n.dot(ray)) < options.min_view_cosine * norms) return;
    mesh.faces.insert(mesh.faces.end(), {index[a], index[b], index[c]});
  };
  for (int y = 0; y + 1 < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t a = at(x, y), b = at(x + 1, y), c = at(x, y + 1), d = at(x + 1, y + 1);
      // Split each block along the diagonal whose depths agree better, so that a corner of
      // the room stays a corner.
      const bool split_ad =
          std::abs(depth[a] - depth[d]) <= std::abs(depth[b] - depth[c]) || index[b] == kNone ||
          index[c] == kNone;
      if (split_ad) {
        if (agree({a, c, d})) add_face(a, c, d);
        if (agree({a, d, b})) add_face(a, d, b);
      } else {
        if (agree({a, c, b})) add_face(a, c, b);
        if (agree({b, c, d})) add_face(b, c, d);
      }
    }
  }
  if (options.close_poles) {
    for (const int row : {0, h - 1}) {
      double sum = 0;
      int n = 0;
      for (int x = 0; x < w; ++x) {
        if (index[at(x, row)] != kNone) {
          sum += depth[at(x, row)];
          ++n;
        }
      }
      if (n == 0) continue;
      const Eigen::Vector3d up = r * model.PixelToRay(0.5, row == 0 ? 0.0 : h);
      const uint32_t pole = add_vertex(world_from_camera.position + (sum / n) * up);
      if (vertex_pixel) vertex_pixel->push_back(kNoPixel);
      index.push_back(pole);  // a pseudo-pixel for add_face
      const size_t p = index.size() - 1;
      for (int x = 0; x < w; ++x) {
        const size_t a = at(x, row), b = at(x + 1, row);
        if (index[a] == kNone || index[b] == kNone) continue;
        if (row == 0) {
          add_face(p, a, b);
        } else {
          add_face(p, b, a);
        }
      }
    }
  }
  return mesh;
}

}  // namespace sg3d
