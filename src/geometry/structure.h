// The building's structure in a mesh: faces of walls, floors and ceilings, which are no
// object's (docs/MVC.md, step 5). The project stage labels them background whatever the
// panoramas vote; the real detector cuts them out of its masks (docs/FRAMING.md).
#pragma once

#include <vector>

#include "geometry/mesh.h"

namespace sg3d {

// Per face: part of a storey's walking surface (horizontal, either winding, within 5 cm of a
// floor level of geometry/floors.h) or of a smooth surface of at least 5 m² (connected faces
// sharing a vertex, welded within 1 cm, whose normals differ by less than 10°). No object of
// sg3d's classes has a smooth surface that large (a king-size bed's top is 4.2 m²).
// Linear in faces.
std::vector<bool> StructureFaces(const Mesh& mesh);

}  // namespace sg3d
