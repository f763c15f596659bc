#include "geometry/structure.h"

#include <cmath>

#include "geometry/floors.h"
#include "util/disjoint_sets.h"

namespace sg3d {

namespace {

// Faces of smooth surfaces of at least kStructureArea: connected components of faces that share
// a vertex (welded within kWeld: scans duplicate vertices along seams) and whose normals differ
// by less than kSmoothDeg. Walls, floors and ceilings; no object of sg3d's classes has a smooth
// surface that large (a king-size bed's top is 4.2 m²).
// Linear in faces: the weld is bounded (Mesh::WeldedVertices), and around a vertex each face is
// compared with the next kWindow faces only, which the fans of a depth-made mesh's poles (a
// thousand faces round one vertex) need; a smooth fan stays one component through its
// neighbours.
std::vector<bool> LargeSmoothSurfaces(const Mesh& mesh, const std::vector<Eigen::Vector3d>& normal,
                                      const std::vector<double>& area) {
  constexpr double kStructureArea = 5.0;  // m²
  constexpr double kSmoothDeg = 10.0;
  constexpr double kWeld = 0.01;  // m
  constexpr size_t kWindow = 32;
  const size_t nv = mesh.NumVertices(), nf = mesh.NumFaces();
  const std::vector<uint32_t> weld = mesh.WeldedVertices(kWeld);
  std::vector<uint32_t> start(nv + 1, 0);  // welded vertex → its faces, as a CSR table
  for (size_t i = 0; i < mesh.faces.size(); ++i) ++start[weld[mesh.faces[i]] + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> faces_of(mesh.faces.size()), fill(start.begin(), start.end() - 1);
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
  std::vector<double> region_area(nf, 0.0);
  for (uint32_t f = 0; f < nf; ++f) region_area[regions.Find(f)] += area[f];
  std::vector<bool> large(nf);
  for (uint32_t f = 0; f < nf; ++f) large[f] = region_area[regions.Find(f)] >= kStructureArea;
  return large;
}

}  // namespace

std::vector<bool> StructureFaces(const Mesh& mesh) {
  constexpr double kWalkingSurface = 0.05;  // m; scan noise is millimetres
  const size_t nf = mesh.NumFaces();
  std::vector<Eigen::Vector3d> normal(nf);
  std::vector<double> area(nf);
  for (size_t f = 0; f < nf; ++f) {
    normal[f] = mesh.FaceNormal(f);
    area[f] = mesh.FaceArea(f);
  }
  std::vector<bool> structure = LargeSmoothSurfaces(mesh, normal, area);
  for (const FloorLevel& level : DetectFloors(mesh, {})) {
    for (size_t f = 0; f < nf; ++f) {
      // Either winding: scanned meshes do not orient their faces consistently.
      if (std::abs(normal[f].z()) > 0.9 &&
          std::abs(mesh.FaceCentroid(f).z() - level.z_floor) < kWalkingSurface) {
        structure[f] = true;
      }
    }
  }
  return structure;
}

}  // namespace sg3d
