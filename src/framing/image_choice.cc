#include "framing/image_choice.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace sg3d {

namespace {

// A cell's key: 21 bits per axis (±104 km at 10 cm), so that distinct cells never collide.
uint64_t CellOf(const Eigen::Vector3f& p, double cell) {
  auto axis = [cell](float v) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(v / cell)) + (1 << 20)) &
           ((uint64_t{1} << 21) - 1);
  };
  return axis(p.x()) | (axis(p.y()) << 21) | (axis(p.z()) << 42);
}

}  // namespace

std::vector<bool> ChooseByCoverage(const Mesh& mesh, const std::vector<bool>& structure,
                                   const RaycastScene& scene, const std::vector<PosedImage>& images,
                                   const CoverageChoice& choice, Progress* progress) {
  const float min_cos = static_cast<float>(std::cos(choice.max_angle_deg * M_PI / 180.0));
  std::unordered_map<uint64_t, int> seen_well;  // cell → chosen images that see it well
  std::vector<bool> chosen(images.size(), false);
  std::vector<Ray> rays;
  std::vector<uint64_t> cells;
  for (size_t i = 0; i < images.size(); ++i) {
    const PinholeModel& m = images[i].model;
    const Pose& pose = images[i].world_from_camera;
    const double step = std::max(1.0, static_cast<double>(m.width()) / choice.samples_across);
    rays.clear();
    for (double y = step / 2; y < m.height(); y += step) {
      for (double x = step / 2; x < m.width(); x += step) {
        Ray r;
        r.origin = pose.position.cast<float>();
        r.direction = pose.DirectionToWorld(m.PixelToRay(x, y)).cast<float>();
        rays.push_back(r);
      }
    }
    const std::vector<RayHit> hits = scene.FirstHits(rays);
    cells.clear();
    for (size_t k = 0; k < hits.size(); ++k) {
      if (hits[k].face == kInvalidFace || structure[hits[k].face]) continue;
      const Eigen::Vector3f& d = rays[k].direction;  // unit: PixelToRay's ray, rotated
      if (std::abs(mesh.FaceNormal(hits[k].face).cast<float>().dot(d)) < min_cos) continue;
      // 1 mm short of the hit, toward the camera: a surface on a cell boundary (a synthetic
      // wall at x = 5 m) is then in one cell from every view on its side, not in either by the
      // float rounding of each ray.
      cells.push_back(CellOf(rays[k].origin + (hits[k].t - 1e-3f) * d, choice.cell_m));
    }
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    size_t fresh = 0;
    for (uint64_t c : cells) {
      auto it = seen_well.find(c);
      if (it == seen_well.end() || it->second < choice.views) ++fresh;
    }
    if (!cells.empty() &&
        static_cast<double>(fresh) >= choice.min_new_share * static_cast<double>(cells.size())) {
      chosen[i] = true;
      for (uint64_t c : cells) ++seen_well[c];
    }
    if (progress) progress->Add();
  }
  return chosen;
}

}  // namespace sg3d
