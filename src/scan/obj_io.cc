// OBJ through tinyobjloader. Per-face properties kept: "material" (the material index, −1 for
// none) and "shape" (the index of the o/g group), which importers of semantic OBJ files
// (2D-3D-S) need.
#include <tiny_obj_loader.h>

#include "scan/mesh_io.h"
#include "util/error.h"

namespace sg3d {

Mesh ReadObj(const std::string& path) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    std::string err = reader.Error();
    while (!err.empty() && err.back() == '\n') err.pop_back();
    Fail(path, ": cannot read OBJ: ", err.empty() ? "unknown error" : err);
  }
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
  return mesh;
}

}  // namespace sg3d
