#include "scan/mesh_io.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "util/error.h"
#include "util/limits.h"

namespace sg3d {

Mesh ReadMesh(const std::string& path) {
  if (!std::filesystem::exists(path)) Fail(path, ": mesh file not found");
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext == ".ply") return ReadPly(path);
  if (ext == ".obj") return ReadObj(path);
  Fail(path, ": unsupported mesh format '", ext, "' (expected .ply or .obj)");
}

MeshReport ValidateMesh(const Mesh& mesh, const std::string& path) {
  if (mesh.NumFaces() == 0) Fail(path, ": the mesh has no faces");
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!std::isfinite(mesh.vertices[i])) {
      Fail(path, ": vertex ", i / 3, ": coordinate ", "xyz"[i % 3], " is ", mesh.vertices[i],
           ", expected a finite number");
    }
    if (std::abs(mesh.vertices[i]) > limits::kMaxCoordinate) {
      Fail(path, ": vertex ", i / 3, ": coordinate ", "xyz"[i % 3], " is ", mesh.vertices[i],
           ", outside the coordinate limit of ±", limits::kMaxCoordinate, " m");
    }
  }
  for (const auto& [name, values] : mesh.face_properties) {
    for (size_t f = 0; f < values.size(); ++f) {
      if (!std::isfinite(values[f])) {
        Fail(path, ": face ", f, ": property ", name, " is ", values[f],
             ", expected a finite number");
      }
    }
  }
  if (mesh.NumVertices() > limits::kMaxVertices || mesh.NumFaces() > limits::kMaxFaces) {
    Fail(path, ": ", mesh.NumVertices(), " vertices and ", mesh.NumFaces(),
         " faces: over the limits of ", limits::kMaxVertices, " and ", limits::kMaxFaces);
  }
  const size_t nv = mesh.NumVertices();
  MeshReport report;
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    const uint32_t a = mesh.faces[3 * f], b = mesh.faces[3 * f + 1], c = mesh.faces[3 * f + 2];
    for (uint32_t i : {a, b, c}) {
      if (i >= nv) {
        Fail(path, ": face ", f, ": vertex index ", i, " out of range (the mesh has ", nv,
             " vertices)");
      }
    }
    if (a == b || b == c || a == c || mesh.FaceCross(f).squaredNorm() == 0.0) {
      ++report.degenerate_faces;
    }
  }
  return report;
}

}  // namespace sg3d
