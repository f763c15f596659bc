#include "rooms/segment.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <opencv2/imgproc.hpp>
#include <queue>

#include "util/error.h"
#include "util/majority.h"

namespace sg3d {

void SegmentOptions::Check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) Fail("rooms: ", name, " must be > 0, got ", v);
  };
  positive(histogram_bin, "histogram_bin");
  positive(min_storey_height, "min_storey_height");
  positive(cell, "cell");
  positive(passage_width, "passage_width");
  if (cell > 1.0) Fail("rooms: cell must be at most 1 m, got ", cell);
  if (!(min_floor_share > 0 && min_floor_share <= 1)) {
    Fail("rooms: min_floor_share must be in (0, 1], got ", min_floor_share);
  }
  if (!(wall_band_low >= 0 && wall_band_high > wall_band_low)) {
    Fail("rooms: the wall band must satisfy 0 <= low < high, got ", wall_band_low, "..",
         wall_band_high);
  }
  if (!(min_room_area >= 0)) Fail("rooms: min_room_area must be >= 0, got ", min_room_area);
  if (!(wall_band_ceiling_share >= 0 && wall_band_ceiling_share <= 1)) {
    Fail("rooms: wall_band_ceiling_share must be in [0, 1], got ", wall_band_ceiling_share);
  }
  if (!(floor_closing >= 0)) Fail("rooms: floor_closing must be >= 0, got ", floor_closing);
}

namespace {

constexpr double kBelowFloor = 0.3;     // m, a storey's faces start this far below its floor
constexpr double kWallOffset = 0.15;    // m, a vertical face belongs to the room in front of it
constexpr double kBelowCeiling = 0.15;  // m: faces this close under the ceiling are the ceiling's

// Calls `fn` on points spread over the triangle no more than `step` apart.
template <typename Fn>
void SampleTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    double step, Fn&& fn) {
  const double longest = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
  const int n = std::max(1, static_cast<int>(std::ceil(longest / step)));
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; i + j <= n; ++j) {
      fn(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
    }
  }
}

struct Grid {
  double x0 = 0, y0 = 0, cell = 0.1;
  int width = 0, height = 0;
  bool Cell(const Eigen::Vector3d& p, int* i, int* j) const {
    *i = static_cast<int>(std::floor((p.x() - x0) / cell));
    *j = static_cast<int>(std::floor((p.y() - y0) / cell));
    return *i >= 0 && *j >= 0 && *i < width && *j < height;
  }
};

// Grid over the faces of floor `f`, with a border of free margin.
Grid MakeGrid(const Mesh& mesh, const std::vector<int>& face_floor, int f, double cell) {
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (size_t k = 0; k < face_floor.size(); ++k) {
    if (face_floor[k] != f) continue;
    for (int v = 0; v < 3; ++v) {
      const Eigen::Vector3d p = mesh.FaceVertex(k, v);
      lo = lo.cwiseMin(p.head<2>());
      hi = hi.cwiseMax(p.head<2>());
    }
  }
  Grid g;
  g.cell = cell;
  if (lo.x() > hi.x()) return g;
  const double margin = 3 * cell;
  g.x0 = lo.x() - margin;
  g.y0 = lo.y() - margin;
  g.width = static_cast<int>(std::ceil((hi.x() - lo.x() + 2 * margin) / cell));
  g.height = static_cast<int>(std::ceil((hi.y() - lo.y() + 2 * margin) / cell));
  return g;
}

// Room of the nearest labelled cell for every cell (4-neighbour breadth-first growth).
std::vector<int32_t> NearestLabels(const std::vector<int32_t>& region, int w, int h) {
  std::vector<int32_t> nearest = region;
  std::deque<int> queue;
  for (int k = 0; k < w * h; ++k) {
    if (nearest[k] >= 0) queue.push_back(k);
  }
  while (!queue.empty()) {
    const int k = queue.front();
    queue.pop_front();
    const int i = k % w, j = k / w;
    const int next[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
    for (const auto& q : next) {
      if (q[0] < 0 || q[1] < 0 || q[0] >= w || q[1] >= h) continue;
      const int m = q[1] * w + q[0];
      if (nearest[m] < 0) {
        nearest[m] = nearest[k];
        queue.push_back(m);
      }
    }
  }
  return nearest;
}

std::vector<int> FaceFloors(const Mesh& mesh, const RoomSegmentation& s) {
  std::vector<int> out(mesh.NumFaces());
  for (size_t f = 0; f < mesh.NumFaces(); ++f) out[f] = s.FloorOf(mesh.FaceCentroid(f).z());
  return out;
}

// The point whose cell decides a face's room: vertical faces look into the room in front.
Eigen::Vector3d FaceProbe(const Mesh& mesh, size_t f) {
  Eigen::Vector3d p = mesh.FaceCentroid(f);
  const Eigen::Vector3d n = mesh.FaceNormal(f);
  const Eigen::Vector2d nxy = n.head<2>();
  if (std::abs(n.z()) < 0.7 && nxy.norm() > 0) p.head<2>() += kWallOffset * nxy.normalized();
  return p;
}

void Rasterize(const Mesh& mesh, size_t f, const Grid& g, double z_lo, double z_hi,
               cv::Mat1b* mask) {
  SampleTriangle(mesh.FaceVertex(f, 0), mesh.FaceVertex(f, 1), mesh.FaceVertex(f, 2), 0.5 * g.cell,
                 [&](const Eigen::Vector3d& p) {
                   int i, j;
                   if (p.z() >= z_lo && p.z() <= z_hi && g.Cell(p, &i, &j)) (*mask)(j, i) = 255;
                 });
}

// Marker watershed on the distance map: cells join the room of the neighbour that reached
// them, in order of decreasing distance to obstacles, so rooms meet at the narrowest places.
void Flood(const cv::Mat1f& dist, const cv::Mat1b& free, std::vector<int32_t>* label) {
  const int w = dist.cols, h = dist.rows;
  using Item = std::pair<float, int>;  // distance, cell
  std::priority_queue<Item> queue;
  auto push_neighbours = [&](int k) {
    const int i = k % w, j = k / w;
    const int next[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
    for (const auto& q : next) {
      if (q[0] < 0 || q[1] < 0 || q[0] >= w || q[1] >= h) continue;
      const int m = q[1] * w + q[0];
      if ((*label)[m] < 0 && free(q[1], q[0])) queue.push({dist(q[1], q[0]), m});
    }
  };
  for (int k = 0; k < w * h; ++k) {
    if ((*label)[k] >= 0) push_neighbours(k);
  }
  while (!queue.empty()) {
    const int k = queue.top().second;
    queue.pop();
    if ((*label)[k] >= 0) continue;
    const int i = k % w, j = k / w;
    // Take the label of the labelled neighbour farthest from obstacles.
    int32_t best = -1;
    float best_d = -1;
    const int next[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
    for (const auto& q : next) {
      if (q[0] < 0 || q[1] < 0 || q[0] >= w || q[1] >= h) continue;
      const int m = q[1] * w + q[0];
      if ((*label)[m] >= 0 && dist(q[1], q[0]) > best_d)
        best = (*label)[m], best_d = dist(q[1], q[0]);
    }
    (*label)[k] = best;
    push_neighbours(k);
  }
}

// Rooms below min_room_area join the neighbour they share most boundary with; labels are
// then renumbered from `first`. Returns the number of rooms.
int MergeSmall(std::vector<int32_t>* label, int w, int h, int count, double min_cells, int first) {
  std::vector<int64_t> area(count, 0);
  for (int32_t l : *label) {
    if (l >= 0) ++area[l];
  }
  std::vector<int32_t> target(count);
  for (int r = 0; r < count; ++r) target[r] = r;
  for (int r = 0; r < count; ++r) {
    if (area[r] >= min_cells) continue;
    std::map<int32_t, int> shared;
    for (int j = 0; j < h; ++j) {
      for (int i = 0; i + 1 < w; ++i) {
        const int32_t a = (*label)[j * w + i], b = (*label)[j * w + i + 1];
        if (a == r && b >= 0 && b != r) ++shared[b];
        if (b == r && a >= 0 && a != r) ++shared[a];
      }
    }
    for (int j = 0; j + 1 < h; ++j) {
      for (int i = 0; i < w; ++i) {
        const int32_t a = (*label)[j * w + i], b = (*label)[(j + 1) * w + i];
        if (a == r && b >= 0 && b != r) ++shared[b];
        if (b == r && a >= 0 && a != r) ++shared[a];
      }
    }
    const int32_t best = Majority(shared, int32_t{-1});
    if (best >= 0) {
      for (int32_t& l : *label) {
        if (l == r) l = best;
      }
      area[best] += area[r];
      area[r] = 0;
    }
  }
  std::vector<int32_t> renumber(count, -1);
  int next = 0;
  for (int32_t& l : *label) {
    if (l < 0) continue;
    if (renumber[l] < 0) renumber[l] = next++;
    l = renumber[l] + first;
  }
  return next;
}

}  // namespace

int32_t FloorGrid::At(const std::vector<int32_t>& g, double x, double y) const {
  const int i = static_cast<int>(std::floor((x - x0) / cell));
  const int j = static_cast<int>(std::floor((y - y0) / cell));
  if (i < 0 || j < 0 || i >= width || j >= height) return -1;
  return g[static_cast<size_t>(j) * width + i];
}

int RoomSegmentation::FloorOf(double z) const {
  int f = -1;
  for (size_t k = 0; k < floors.size(); ++k) {
    if (z >= floors[k].z_floor - kBelowFloor) f = static_cast<int>(k);
  }
  return f;
}

int32_t RoomSegmentation::RoomAt(const Eigen::Vector3d& p) const {
  const int f = FloorOf(p.z());
  if (f < 0 || f >= static_cast<int>(grids.size())) return -1;
  const FloorGrid& g = grids[f];
  const int32_t r = g.At(g.region, p.x(), p.y());
  return r >= 0 ? r : g.At(g.nearest, p.x(), p.y());
}

RoomSegmentation SegmentRooms(const Mesh& mesh, const SegmentOptions& o) {
  o.Check();
  RoomSegmentation s;
  s.floors = DetectFloors(mesh, o);
  s.face_floor = FaceFloors(mesh, s);
  s.face_room.assign(mesh.NumFaces(), -1);
  int rooms = 0;
  for (int f = 0; f < static_cast<int>(s.floors.size()); ++f) {
    const Grid g = MakeGrid(mesh, s.face_floor, f, o.cell);
    FloorGrid out;
    out.x0 = g.x0, out.y0 = g.y0, out.cell = g.cell, out.width = g.width, out.height = g.height;
    if (g.width == 0) {
      s.grids.push_back(out);
      continue;
    }
    const double zf = s.floors[f].z_floor, zc = s.floors[f].z_ceiling;
    // The band's top under this storey's ceiling; lintels lie between it and the ceiling.
    double band_high = o.wall_band_high;
    if (std::isfinite(zc) && o.wall_band_ceiling_share > 0) {
      band_high = std::max(o.wall_band_low + o.cell,
                           std::min(band_high, o.wall_band_ceiling_share * (zc - zf)));
    }
    cv::Mat1b floor_mask(g.height, g.width, uchar(0)), wall(g.height, g.width, uchar(0));
    cv::Mat1b lintel(g.height, g.width, uchar(0));
    for (size_t k = 0; k < mesh.NumFaces(); ++k) {
      if (s.face_floor[k] != f) continue;
      if (IsFloorFace(mesh, k, zf)) {
        Rasterize(mesh, k, g, -1e300, 1e300, &floor_mask);
      } else {
        Rasterize(mesh, k, g, zf + o.wall_band_low, zf + band_high, &wall);
        if (std::isfinite(zc)) Rasterize(mesh, k, g, zf + band_high, zc - kBelowCeiling, &lintel);
      }
    }
    const int r = static_cast<int>(std::lround(o.floor_closing / o.cell));
    if (r > 0) {
      const cv::Mat kernel =
          cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
      // Zero beyond the grid: the default border (as if all floor) would close the floor
      // out to the grid's edge, outside the walls.
      cv::morphologyEx(floor_mask, floor_mask, cv::MORPH_CLOSE, kernel, cv::Point(-1, -1), 1,
                       cv::BORDER_CONSTANT, cv::Scalar(0));
    }
    cv::Mat1b free = floor_mask & ~wall;
    cv::Mat1f dist;
    cv::distanceTransform(free, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    dist *= static_cast<float>(o.cell);  // metres to the nearest obstacle
    cv::Mat1b core = dist > static_cast<float>(0.5 * o.passage_width);
    cv::Mat1i cores, stats;
    cv::Mat centroids;
    const int n = cv::connectedComponentsWithStats(core, cores, stats, centroids, 4, CV_32S);
    std::vector<int32_t> label(static_cast<size_t>(g.width) * g.height, -1);
    for (int j = 0; j < g.height; ++j) {
      for (int i = 0; i < g.width; ++i) {
        if (cores(j, i) > 0) label[j * g.width + i] = cores(j, i) - 1;
      }
    }
    // Spaces the doors close off: free space less the door cells (under a lintel, one cell
    // wider each side), in pieces. A piece with no core of its own is too narrow for one (a
    // closet, a pantry, a corridor under 1 m): it seeds a room if it is large enough.
    int seeds = std::max(0, n - 1);
    {
      cv::Mat1b doors = lintel & free;
      cv::dilate(doors, doors, cv::Mat1b::ones(3, 3));
      const cv::Mat1b closed = free & ~doors;
      cv::Mat1i pieces;
      const int m = cv::connectedComponents(closed, pieces, 4, CV_32S);
      std::vector<char> has_core(m, 0);
      std::vector<int64_t> area(m, 0);
      for (int j = 0; j < g.height; ++j) {
        for (int i = 0; i < g.width; ++i) {
          const int p = pieces(j, i);
          if (p <= 0) continue;
          ++area[p];
          if (cores(j, i) > 0) has_core[p] = 1;
        }
      }
      std::vector<int32_t> seed_of(m, -1);
      for (int p = 1; p < m; ++p) {
        if (!has_core[p] &&
            area[p] * o.cell * o.cell >= std::max(o.min_room_area, o.cell * o.cell)) {
          seed_of[p] = seeds++;
        }
      }
      for (int j = 0; j < g.height; ++j) {
        for (int i = 0; i < g.width; ++i) {
          const int p = pieces(j, i);
          if (p > 0 && seed_of[p] >= 0) label[j * g.width + i] = seed_of[p];
        }
      }
    }
    Flood(dist, free, &label);
    const int count =
        MergeSmall(&label, g.width, g.height, seeds, o.min_room_area / (o.cell * o.cell), rooms);
    for (int k = 0; k < count; ++k) s.room_floor.push_back(f);
    rooms += count;
    out.region = std::move(label);
    out.nearest = NearestLabels(out.region, g.width, g.height);
    for (size_t k = 0; k < mesh.NumFaces(); ++k) {
      if (s.face_floor[k] != f) continue;
      const Eigen::Vector3d p = FaceProbe(mesh, k);
      s.face_room[k] = out.At(out.nearest, p.x(), p.y());
    }
    s.grids.push_back(std::move(out));
  }
  return s;
}

RoomSegmentation RoomsFromLabels(const Mesh& mesh, const std::vector<int32_t>& face_room,
                                 int num_rooms, const SegmentOptions& o) {
  o.Check();
  SG3D_CHECK(face_room.size() == mesh.NumFaces(), "one room label per face");
  RoomSegmentation s;
  s.floors = DetectFloors(mesh, o);
  s.face_floor = FaceFloors(mesh, s);
  s.face_room = face_room;
  // A room's floor: where most of its faces are.
  std::vector<std::map<int, size_t>> votes(num_rooms);
  for (size_t k = 0; k < face_room.size(); ++k) {
    if (face_room[k] >= 0 && s.face_floor[k] >= 0) ++votes[face_room[k]][s.face_floor[k]];
  }
  s.room_floor.assign(num_rooms, -1);
  for (int r = 0; r < num_rooms; ++r) s.room_floor[r] = Majority(votes[r], -1);
  for (int f = 0; f < static_cast<int>(s.floors.size()); ++f) {
    const Grid g = MakeGrid(mesh, s.face_floor, f, o.cell);
    FloorGrid out;
    out.x0 = g.x0, out.y0 = g.y0, out.cell = g.cell, out.width = g.width, out.height = g.height;
    out.region.assign(static_cast<size_t>(g.width) * g.height, -1);
    for (size_t k = 0; k < mesh.NumFaces(); ++k) {
      if (s.face_floor[k] != f || face_room[k] < 0 || !IsFloorFace(mesh, k, s.floors[f].z_floor)) {
        continue;
      }
      SampleTriangle(mesh.FaceVertex(k, 0), mesh.FaceVertex(k, 1), mesh.FaceVertex(k, 2),
                     0.5 * g.cell, [&](const Eigen::Vector3d& p) {
                       int i, j;
                       if (g.Cell(p, &i, &j)) out.region[j * g.width + i] = face_room[k];
                     });
    }
    out.nearest = NearestLabels(out.region, g.width, g.height);
    s.grids.push_back(std::move(out));
  }
  return s;
}

}  // namespace sg3d
