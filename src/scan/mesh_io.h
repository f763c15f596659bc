// Mesh files: PLY (binary little/big-endian or ASCII) and OBJ (tinyobjloader).
// Readers triangulate polygons as fans and keep extra per-face properties in
// Mesh::face_properties. They check the file's structure (truncation, counts, types);
// ValidateMesh checks the values.
#pragma once

#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace sg3d {

// Dispatches on the extension (.ply, .obj, case-insensitive).
Mesh ReadMesh(const std::string& path);
Mesh ReadPly(const std::string& path);
Mesh ReadObj(const std::string& path);
// The same from the file's bytes in memory; `path` only names it in errors (fuzz targets).
Mesh ParsePly(const std::vector<char>& data, const std::string& path);
Mesh ParseObj(const std::string& text, const std::string& path);

enum class PlyFormat { kBinaryLittleEndian, kAscii };
// Writes vertices (float x, y, z; uchar r, g, b if present), faces (uchar count, int indices)
// and each face property as a double.
// Face properties are written as double, those named in `int_face_properties` as int (as
// Matterport3D's house segmentations carry face_material, face_segment, face_category).
void WritePly(const Mesh& mesh, const std::string& path,
              PlyFormat format = PlyFormat::kBinaryLittleEndian,
              const std::vector<std::string>& int_face_properties = {});

struct MeshReport {
  size_t degenerate_faces = 0;  // repeated vertex or zero area: kept, so that face ids hold
};

// Throws sg3d::Error naming `path` and the element for an empty mesh, a non-finite vertex
// coordinate or a vertex index out of range.
MeshReport ValidateMesh(const Mesh& mesh, const std::string& path);

}  // namespace sg3d
