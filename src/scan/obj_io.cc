// OBJ through tinyobjloader. Per-face properties kept: "material" (the material index, −1 for
// none) and "shape" (the index of the o/g group), which importers of semantic OBJ files
// (2D-3D-S) need.
#include <tiny_obj_loader.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "scan/mesh_io.h"
#include "util/error.h"
#include "util/limits.h"

namespace sg3d {

namespace {

struct ObjCounts {
  size_t vertices = 0;
  size_t triangles = 0;  // after fan triangulation
};

// tinyobjloader reads `v nan 0 0`, `v a b c` and `v 1 2` as zeros and drops `f 1 2`, which
// would shift every later face id (and so every label file): check every v and f line first,
// naming the line.
ObjCounts CheckObjLines(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  ObjCounts counts;
  std::string line, word, token;
  for (size_t number = 1; std::getline(in, line); ++number) {
    std::istringstream ls(line);
    if (!(ls >> word)) continue;
    if (word == "v") {
      size_t values = 0;
      while (ls >> token) {
        double v = 0;
        const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
        if (r.ec != std::errc() || r.ptr != token.data() + token.size() || !std::isfinite(v)) {
          Fail(path, ":", number, ": vertex coordinate '", token, "' is not a finite number");
        }
        ++values;
      }
      if (values < 3) Fail(path, ":", number, ": a vertex needs x y z, got ", values, " values");
      ++counts.vertices;
    } else if (word == "f") {
      size_t corners = 0;
      while (ls >> token) {
        long long i = 0;
        const auto r = std::from_chars(token.data(), token.data() + token.size(), i);
        if (r.ec != std::errc() || i == 0 ||
            (r.ptr != token.data() + token.size() && *r.ptr != '/')) {
          Fail(path, ":", number, ": face corner '", token, "' is not a vertex index");
        }
        ++corners;
      }
      if (corners < 3) Fail(path, ":", number, ": a face needs 3 vertices, got ", corners);
      counts.triangles += corners - 2;
    }
  }
  return counts;
}

// The mesh tinyobjloader read, checked against the counts of CheckObjLines.
Mesh MeshOf(const tinyobj::ObjReader& reader, const ObjCounts& expected, const std::string& path) {
  const auto& attrib = reader.GetAttrib();
  Mesh mesh;
  mesh.vertices.assign(attrib.vertices.begin(), attrib.vertices.end());
  auto& material = mesh.face_properties["material"];
  auto& shape_index = mesh.face_properties["shape"];
  const auto& shapes = reader.GetShapes();
  for (size_t s = 0; s < shapes.size(); ++s) {
    const auto& m = shapes[s].mesh;
    size_t offset = 0;
    for (size_t f = 0; f < m.num_face_vertices.size(); ++f) {
      const size_t n = m.num_face_vertices[f];
      if (n != 3) Fail(path, ": shape ", s, " face ", f, ": not triangulated (", n, " vertices)");
      for (size_t k = 0; k < 3; ++k) {
        const int vi = m.indices[offset + k].vertex_index;
        if (vi < 0) Fail(path, ": shape ", s, " face ", f, ": vertex index out of range");
        mesh.faces.push_back(static_cast<uint32_t>(vi));
      }
      material.push_back(f < m.material_ids.size() ? m.material_ids[f] : -1);
      shape_index.push_back(static_cast<double>(s));
      offset += n;
    }
  }
  if (mesh.NumVertices() != expected.vertices || mesh.NumFaces() != expected.triangles) {
    Fail(path, ": read ", mesh.NumVertices(), " vertices and ", mesh.NumFaces(),
         " triangles, but the file has ", expected.vertices, " and ", expected.triangles);
  }
  return mesh;
}

[[noreturn]] void ReaderFailed(const tinyobj::ObjReader& reader, const std::string& path) {
  std::string err = reader.Error();
  while (!err.empty() && err.back() == '\n') err.pop_back();
  Fail(path, ": cannot read OBJ: ", err.empty() ? "unknown error" : err);
}

tinyobj::ObjReaderConfig Config() {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  return config;
}

}  // namespace

Mesh ReadObj(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, ": cannot open mesh file");
  std::ostringstream text;
  text << in.rdbuf();
  const ObjCounts expected = CheckObjLines(text.str(), path);
  tinyobj::ObjReader reader;  // from the file: it finds the mtllib next to it
  if (!reader.ParseFromFile(path, Config())) ReaderFailed(reader, path);
  return MeshOf(reader, expected, path);
}

Mesh ParseObj(const std::string& text, const std::string& path) {
  const ObjCounts expected = CheckObjLines(text, path);
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(text, "", Config())) ReaderFailed(reader, path);
  return MeshOf(reader, expected, path);
}

}  // namespace sg3d
