#include "geometry/structure.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "geometry/floors.h"
#include "util/disjoint_sets.h"

namespace sg3d {

namespace {

// Smooth surfaces: connected components of faces that share a vertex (welded within kWeld:
// scans duplicate vertices along seams) and whose normals differ by less than kSmoothDeg, with
// each one's area.
// Linear in faces: the weld is bounded (Mesh::WeldedVertices), and around a vertex each face is
// compared with the next kWindow faces only, which the fans of a depth-made mesh's poles (a
// thousand faces round one vertex) need; a smooth fan stays one component through its
// neighbours.
struct SmoothSurfaces {
  std::vector<uint32_t> region;  // per face, its component's root
  std::vector<double> area;      // per root, m²
  // Welded vertex → its faces, as a CSR table: faces_of[start[v] .. start[v + 1]).
  std::vector<uint32_t> weld, start, faces_of;
};

SmoothSurfaces FindSmoothSurfaces(const Mesh& mesh, const std::vector<Eigen::Vector3d>& normal,
                                  const std::vector<double>& area) {
  constexpr double kSmoothDeg = 10.0;
  constexpr double kWeld = 0.01;  // m
  constexpr size_t kWindow = 32;
  const size_t nv = mesh.NumVertices(), nf = mesh.NumFaces();
  SmoothSurfaces out;
  out.weld = mesh.WeldedVertices(kWeld);
  const std::vector<uint32_t>& weld = out.weld;
  std::vector<uint32_t>& start = out.start;
  start.assign(nv + 1, 0);
  for (size_t i = 0; i < mesh.faces.size(); ++i) ++start[weld[mesh.faces[i]] + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t>& faces_of = out.faces_of;
  faces_of.resize(mesh.faces.size());
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for (uint32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) faces_of[fill[weld[mesh.faces[3 * f + k]]]++] = f;
  }
  const double cos_smooth = std::cos(kSmoothDeg * M_PI / 180.0);
  DisjointSets regions(nf);
  for (size_t v = 0; v < nv; ++v) {
    for (uint32_t i = start[v]; i < start[v + 1]; ++i) {
      const uint32_t f = faces_of[i];
      for (uint32_t j = i + 1; j < start[v + 1] && j <= i + kWindow; ++j) {
        const uint32_t g = faces_of[j];
        if (g != f && normal[g].dot(normal[f]) > cos_smooth) regions.Union(f, g);
      }
    }
  }
  out.region.resize(nf);
  out.area.assign(nf, 0.0);
  for (uint32_t f = 0; f < nf; ++f) out.area[out.region[f] = regions.Find(f)] += area[f];
  return out;
}

// Speckle in a noisy scan's classes: a face no rule classed takes the class that holds more
// than 60 % of the area of the faces around it (sharing a welded
// vertex; at most kWindow faces either side of it in each vertex's list, for the fans of a
// depth-made mesh's poles), `rounds` times, each round from the last one's classes.
void FillSpeckle(const Mesh& mesh, const SmoothSurfaces& s, const std::vector<double>& area,
                 int rounds, std::vector<StructureClass>* classes) {
  const std::vector<StructureClass> classed = *classes;
  constexpr uint32_t kWindow = 32;
  constexpr double kMajority = 0.6;
  const size_t nf = mesh.NumFaces();
  for (int round = 0; round < rounds; ++round) {
    std::vector<StructureClass> next = *classes;
    for (uint32_t f = 0; f < nf; ++f) {
      if (classed[f] != StructureClass::kNone) continue;
      double votes[kStructureClasses] = {0}, total = 0;
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = s.weld[mesh.faces[3 * f + k]];
        const uint32_t* begin = s.faces_of.data() + s.start[v];
        const uint32_t* end = s.faces_of.data() + s.start[v + 1];
        const uint32_t* at = std::find(begin, end, f);
        for (const uint32_t* g = std::max(begin, at - std::min<ptrdiff_t>(at - begin, kWindow));
             g < std::min(end, at + kWindow + 1); ++g) {
          if (*g == f) continue;
          votes[static_cast<int>((*classes)[*g])] += area[*g];
          total += area[*g];
        }
      }
      for (int c = 0; c < kStructureClasses; ++c) {
        if (total > 0 && votes[c] > kMajority * total) next[f] = static_cast<StructureClass>(c);
      }
    }
    classes->swap(next);
  }
}

// The storey a height is in: the highest floor level at most `below` under it (levels sorted).
const FloorLevel* StoreyOf(const std::vector<FloorLevel>& levels, double z, double below) {
  const FloorLevel* in = nullptr;
  for (const FloorLevel& l : levels) {
    if (l.z_floor <= z + below) in = &l;
  }
  return in;
}

// Where a storey's walls reach up to: near its ceiling, or where it shows none, this high.
double WallTop(const FloorLevel& l) {
  constexpr double kBelowCeiling = 0.3, kNoCeiling = 2.2;  // m
  return std::isfinite(l.z_ceiling) ? l.z_ceiling - kBelowCeiling : l.z_floor + kNoCeiling;
}

// Walls in a noisy scan, whose faces' normals scatter too much to join into large smooth
// surfaces: vertical planes found from two histograms (of the faces' horizontal directions,
// then of their offsets along each direction found), their faces grouped into connected 25 cm
// tiles of the plane, and a group kept when it reaches up to its storey's ceiling (WallTop),
// which furniture stops short of, and spans a metre of height. A face is in a plane when its direction is within 20° of the
// plane's and its centroid within 4 cm of it. Linear in faces.
std::vector<bool> WallPlanes(const Mesh& mesh, const std::vector<Eigen::Vector3d>& normal,
                             const std::vector<double>& area,
                             const std::vector<FloorLevel>& levels) {
  constexpr int kDirBins = 180;       // 1° over [0°, 180°): either winding
  constexpr double kMinDirArea = 4;   // m², a direction the building's walls run in
  constexpr double kDirDeg = 20;      // a face's direction within this of its plane's
  constexpr double kOffsetBin = 0.02;  // m
  constexpr double kMinPlaneArea = 1.0;  // m² within ±1 offset bin
  constexpr int kNear = 2;               // offset bins between a face and its plane
  constexpr double kTile = 0.25;         // m
  // A wall's tiles span this much height: slivers at the ceiling that happen to face sideways
  // in a plane's offset make none.
  constexpr double kMinWallHeight = 1.0;  // m
  const size_t nf = mesh.NumFaces();
  std::vector<bool> wall(nf, false);
  if (levels.empty()) return wall;
  std::vector<double> dir(nf, -1);  // degrees in [0, 180), −1: not vertical
  std::vector<double> hist(kDirBins, 0.0);
  for (size_t f = 0; f < nf; ++f) {
    if (std::abs(normal[f].z()) >= 0.5 || !(area[f] > 0)) continue;
    double a = std::atan2(normal[f].y(), normal[f].x()) * 180.0 / M_PI;
    a = std::fmod(a + 360.0, 180.0);
    dir[f] = a;
    hist[static_cast<int>(a) % kDirBins] += area[f];
  }
  std::vector<double> smooth(kDirBins, 0.0);  // ±3° window, circular
  for (int b = 0; b < kDirBins; ++b) {
    for (int k = -3; k <= 3; ++k) smooth[b] += hist[(b + k + kDirBins) % kDirBins];
  }
  auto apart = [](double a, double b) {  // degrees between two directions, either winding
    const double d = std::fmod(std::abs(a - b), 180.0);
    return std::min(d, 180.0 - d);
  };
  std::vector<double> directions;
  std::vector<int> order(kDirBins);
  for (int b = 0; b < kDirBins; ++b) order[b] = b;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return smooth[a] > smooth[b]; });
  for (int b : order) {
    if (smooth[b] < kMinDirArea) break;
    const double a = b + 0.5;
    if (std::none_of(directions.begin(), directions.end(),
                     [&](double d) { return apart(a, d) < kDirDeg; })) {
      directions.push_back(a);
    }
  }
  struct Tile {
    float z_min = INFINITY, z_max = -INFINITY;
  };
  for (double a : directions) {
    const double r = a * M_PI / 180.0;
    const Eigen::Vector2d n(std::cos(r), std::sin(r)), t(-std::sin(r), std::cos(r));
    std::vector<uint32_t> members;
    std::unordered_map<int64_t, double> offsets;  // offset bin → area
    std::vector<int64_t> bin_of;
    for (uint32_t f = 0; f < nf; ++f) {
      if (dir[f] < 0 || apart(dir[f], a) >= kDirDeg) continue;
      const Eigen::Vector3d c = mesh.FaceCentroid(f);
      const int64_t bin = static_cast<int64_t>(std::floor(n.dot(c.head<2>()) / kOffsetBin));
      members.push_back(f);
      bin_of.push_back(bin);
      offsets[bin] += area[f];
    }
    auto area_at = [&](int64_t b) {
      const auto it = offsets.find(b);
      return it == offsets.end() ? 0.0 : it->second;
    };
    // A plane's bins: those holding kMinPlaneArea with their neighbours; a face belongs to the
    // plane through the nearest such bin within kNear, tiles keyed by that bin.
    std::unordered_map<int64_t, bool> plane_bin;
    auto is_plane = [&](int64_t b) {
      auto [it, added] = plane_bin.emplace(b, false);
      if (added) it->second = area_at(b - 1) + area_at(b) + area_at(b + 1) >= kMinPlaneArea;
      return it->second;
    };
    std::unordered_map<uint64_t, uint32_t> tile_index;  // (plane bin, u, z) → tile
    std::vector<Tile> tiles;
    std::vector<int64_t> face_tile(members.size(), -1);
    auto key = [](int64_t bin, int64_t u, int64_t z) {
      return (static_cast<uint64_t>(bin) & 0x1fffff) << 42 |
             (static_cast<uint64_t>(u) & 0x1fffff) << 21 | (static_cast<uint64_t>(z) & 0x1fffff);
    };
    for (size_t i = 0; i < members.size(); ++i) {
      int64_t plane = 0;
      bool found = false;
      for (int k = 0; k <= kNear && !found; ++k) {
        for (int64_t b : {bin_of[i] - k, bin_of[i] + k}) {
          if (!found && is_plane(b)) plane = b, found = true;
        }
      }
      if (!found) continue;
      const uint32_t f = members[i];
      const Eigen::Vector3d c = mesh.FaceCentroid(f);
      const int64_t u = static_cast<int64_t>(std::floor(t.dot(c.head<2>()) / kTile));
      const int64_t z = static_cast<int64_t>(std::floor(c.z() / kTile));
      const uint64_t k = key(plane, u, z);
      auto [it, added] = tile_index.emplace(k, static_cast<uint32_t>(tiles.size()));
      if (added) tiles.emplace_back();
      Tile& tile = tiles[it->second];
      for (int v = 0; v < 3; ++v) {
        const float vz = mesh.vertices[3 * mesh.faces[3 * f + v] + 2];
        tile.z_min = std::min(tile.z_min, vz);
        tile.z_max = std::max(tile.z_max, vz);
      }
      face_tile[i] = it->second;
    }
    // Connected tiles of a plane (8-neighbourhood in u and z; a bin's neighbours within kNear
    // are the same plane's).
    DisjointSets groups(tiles.size());
    for (const auto& [k, index] : tile_index) {
      const int64_t bin = static_cast<int64_t>(k >> 42), u = static_cast<int64_t>(k >> 21 & 0x1fffff),
                    z = static_cast<int64_t>(k & 0x1fffff);
      for (int64_t db = -kNear; db <= kNear; ++db) {
        for (int64_t du = -1; du <= 1; ++du) {
          for (int64_t dz = -1; dz <= 1; ++dz) {
            const auto it = tile_index.find(key(bin + db, u + du, z + dz));
            if (it != tile_index.end()) groups.Union(index, it->second);
          }
        }
      }
    }
    std::vector<Tile> group(tiles.size());
    for (uint32_t i = 0; i < tiles.size(); ++i) {
      Tile& g = group[groups.Find(i)];
      g.z_min = std::min(g.z_min, tiles[i].z_min);
      g.z_max = std::max(g.z_max, tiles[i].z_max);
    }
    for (size_t i = 0; i < members.size(); ++i) {
      if (face_tile[i] < 0) continue;
      const Tile& g = group[groups.Find(static_cast<uint32_t>(face_tile[i]))];
      const FloorLevel* l = StoreyOf(levels, g.z_min, 0.05);
      if (l && g.z_max >= WallTop(*l) && g.z_max - g.z_min >= kMinWallHeight) {
        wall[members[i]] = true;
      }
    }
  }
  return wall;
}

}  // namespace

const char* StructureClassName(StructureClass c) {
  switch (c) {
    case StructureClass::kWall:
      return "wall";
    case StructureClass::kFloor:
      return "floor";
    case StructureClass::kCeiling:
      return "ceiling";
    case StructureClass::kDoor:
      return "door";
    case StructureClass::kWindow:
      return "window";
    case StructureClass::kNone:
      break;
  }
  return "";
}

std::optional<StructureClass> ParseStructureClass(const std::string& name) {
  for (int k = 1; k < kStructureClasses; ++k) {
    if (name == StructureClassName(static_cast<StructureClass>(k))) {
      return static_cast<StructureClass>(k);
    }
  }
  return std::nullopt;
}

namespace {

// StructureClasses; without `noise_rules`, the first rule's classes only (StructureFaces).
std::vector<StructureClass> Classify(const Mesh& mesh, std::vector<bool>* core, bool noise_rules) {
  constexpr double kWalkingSurface = 0.05;  // m; scan noise is millimetres
  constexpr double kCeilingAbove = 1.8;     // m above the floor below: no step is that high
  // No object of sg3d's classes has a smooth surface that large (a king-size bed's top is
  // 4.2 m²).
  constexpr double kStructureArea = 5.0;  // m²
  // A noisy scan's floor and ceiling: faces within this of a storey's floor or ceiling height
  // whose normals are this near vertical.
  constexpr double kLevel = 0.05, kLooseNz = 0.6;
  const size_t nf = mesh.NumFaces();
  std::vector<Eigen::Vector3d> normal(nf);
  std::vector<double> area(nf);
  for (size_t f = 0; f < nf; ++f) {
    normal[f] = mesh.FaceNormal(f);
    area[f] = mesh.FaceArea(f);
  }
  const SmoothSurfaces smooth = FindSmoothSurfaces(mesh, normal, area);
  std::vector<FloorLevel> levels = DetectFloors(mesh, {});
  std::sort(levels.begin(), levels.end(),
            [](const FloorLevel& a, const FloorLevel& b) { return a.z_floor < b.z_floor; });
  std::vector<StructureClass> out(nf, StructureClass::kNone);
  // StructureFaces: walking surfaces and large smooth surfaces.
  for (size_t f = 0; f < nf; ++f) {
    const bool large = smooth.area[smooth.region[f]] >= kStructureArea;
    // Either winding: scanned meshes do not orient their faces consistently.
    if (std::abs(normal[f].z()) <= 0.9) {
      if (large) out[f] = StructureClass::kWall;
      continue;
    }
    const double z = mesh.FaceCentroid(f).z();
    const FloorLevel* l = StoreyOf(levels, z, kWalkingSurface);
    const double height = l ? z - l->z_floor : 0.0;
    if (l && height < kWalkingSurface) {
      out[f] = StructureClass::kFloor;  // a walking surface, large or not
    } else if (large) {
      out[f] = l && height >= kCeilingAbove ? StructureClass::kCeiling : StructureClass::kFloor;
    }
  }
  std::vector<bool> first(nf);
  for (size_t f = 0; f < nf; ++f) first[f] = out[f] != StructureClass::kNone;
  if (core) *core = first;
  if (!noise_rules) return out;
  // What noise hides from the rule above: faces at a storey's floor or ceiling height whose
  // normals are near vertical, and the walls of WallPlanes.
  const std::vector<bool> walls = WallPlanes(mesh, normal, area, levels);
  for (size_t f = 0; f < nf; ++f) {
    if (out[f] != StructureClass::kNone) continue;
    const double z = mesh.FaceCentroid(f).z();
    const FloorLevel* l = StoreyOf(levels, z, kLevel);
    // Within kLevel of a height: near-vertical normal, or all three vertices (the slivers round
    // a depth-made mesh's poles, whose normals say nothing).
    auto at = [&](double height) {
      if (std::abs(z - height) >= kLevel) return false;
      if (std::abs(normal[f].z()) > kLooseNz) return true;
      for (int k = 0; k < 3; ++k) {
        if (std::abs(mesh.vertices[3 * mesh.faces[3 * f + k] + 2] - height) >= kLevel) return false;
      }
      return true;
    };
    if (l && at(l->z_floor)) {
      out[f] = StructureClass::kFloor;
    } else if (l && std::isfinite(l->z_ceiling) && at(l->z_ceiling)) {
      out[f] = StructureClass::kCeiling;
    } else if (walls[f]) {
      out[f] = StructureClass::kWall;
    }
  }
  FillSpeckle(mesh, smooth, area, 2, &out);
  return out;
}

}  // namespace

std::vector<bool> StructureFaces(const Mesh& mesh) {
  std::vector<bool> core;
  Classify(mesh, &core, false);
  return core;
}

std::vector<StructureClass> StructureClasses(const Mesh& mesh, std::vector<bool>* core) {
  return Classify(mesh, core, true);
}

}  // namespace sg3d
