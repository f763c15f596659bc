#include "geometry/floors.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace sg3d {

namespace {

constexpr double kUp = 0.9;  // |n_z| of a horizontal face

// Weighted mean height of the faces whose centroid lies within one bin of `z`.
double RefineLevel(const std::vector<std::pair<double, double>>& z_area, double z, double bin) {
  double sum = 0, weight = 0;
  for (const auto& [fz, a] : z_area) {
    if (std::abs(fz - z) <= bin) sum += fz * a, weight += a;
  }
  return weight > 0 ? sum / weight : z;
}

// Peaks of an area histogram, largest first, at least `separation` apart and holding at
// least `share` of the largest.
std::vector<double> Peaks(const std::vector<std::pair<double, double>>& z_area, double bin,
                          double share, double separation) {
  if (z_area.empty()) return {};
  double lo = z_area[0].first, hi = lo;
  for (const auto& [z, a] : z_area) lo = std::min(lo, z), hi = std::max(hi, z);
  const size_t n = static_cast<size_t>((hi - lo) / bin) + 1;
  std::vector<double> hist(n, 0.0);
  for (const auto& [z, a] : z_area) hist[static_cast<size_t>((z - lo) / bin)] += a;
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return hist[a] > hist[b]; });
  std::vector<double> peaks;
  const double largest = hist[order[0]];
  for (size_t i : order) {
    if (hist[i] < share * largest || hist[i] <= 0) break;
    const double z = RefineLevel(z_area, lo + (i + 0.5) * bin, bin);
    bool apart = true;
    for (double p : peaks) apart = apart && std::abs(p - z) >= separation;
    if (apart) peaks.push_back(z);
  }
  return peaks;
}

}  // namespace

bool IsFloorFace(const Mesh& mesh, size_t f, double z_floor, double tolerance) {
  return mesh.FaceUp(f) && std::abs(mesh.FaceCentroid(f).z() - z_floor) < tolerance;
}

std::vector<FloorLevel> DetectFloors(const Mesh& mesh, const FloorOptions& o) {
  std::vector<std::pair<double, double>> up, down;  // (centroid z, area)
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    const Eigen::Vector3d n = mesh.FaceNormal(f);
    if (n.z() > kUp) up.emplace_back(mesh.FaceCentroid(f).z(), mesh.FaceArea(f));
    if (n.z() < -kUp) down.emplace_back(mesh.FaceCentroid(f).z(), mesh.FaceArea(f));
  }
  std::vector<double> z = Peaks(up, o.histogram_bin, o.min_floor_share, o.min_storey_height);
  std::sort(z.begin(), z.end());
  std::vector<FloorLevel> floors;
  for (size_t k = 0; k < z.size(); ++k) {
    FloorLevel level;
    level.z_floor = z[k];
    const double top = k + 1 < z.size() ? z[k + 1] : 1e300;
    std::vector<std::pair<double, double>> above;
    for (const auto& za : down) {
      if (za.first > z[k] + 1.5 && za.first < top) above.push_back(za);
    }
    const std::vector<double> c = Peaks(above, o.histogram_bin, 1.0, 0.0);
    level.z_ceiling = c.empty() ? NAN : c[0];
    floors.push_back(level);
  }
  return floors;
}

}  // namespace sg3d
