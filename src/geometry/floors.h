// Storeys of a building mesh: the walking surfaces found in the histogram of upward-facing
// surface area over height (docs/ROOMS.md). World frame, metres, z up. The rooms stage
// segments each storey; the project stage keeps the walking surface out of objects.
#pragma once

#include <vector>

#include "geometry/mesh.h"

namespace sg3d {

struct FloorOptions {
  double histogram_bin = 0.05;     // m, height bins of the upward-facing area histogram
  double min_floor_share = 0.2;    // a storey's peak holds ≥ this share of the largest peak
  double min_storey_height = 1.8;  // m, between two walking surfaces
};

struct FloorLevel {
  double z_floor = 0;    // walking surface, m
  double z_ceiling = 0;  // largest downward-facing peak above it, m (NAN: none seen)
};

// A storey's walking surface: faces facing up within `tolerance` of its height. Floor areas
// (attributes stage) and plans use kFloorTolerance.
inline constexpr double kFloorTolerance = 0.15;  // m
bool IsFloorFace(const Mesh& mesh, size_t face, double z_floor, double tolerance = kFloorTolerance);

// Storeys: peaks of the histogram that hold at least min_floor_share of the largest one, at
// least min_storey_height apart. Lowest first.
std::vector<FloorLevel> DetectFloors(const Mesh& mesh, const FloorOptions& options);

}  // namespace sg3d
