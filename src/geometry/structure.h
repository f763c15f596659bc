// The building's structure in a mesh: faces of walls, floors and ceilings, which are no
// object's (docs/MVC.md, step 5). The project stage labels them background whatever the
// panoramas vote; the real detector cuts them out of its masks (docs/FRAMING.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace sg3d {

// What a structure face is (table face_structure, docs/MVC.md "Structure classes"): the stuff of a view's
// panoptic labels (docs/EXPORT.md, psg). Doors and windows come from annotations only: no
// geometric rule tells a closed door from the wall around it.
enum class StructureClass : uint8_t { kNone = 0, kWall, kFloor, kCeiling, kDoor, kWindow };
constexpr int kStructureClasses = 6;  // with kNone

const char* StructureClassName(StructureClass c);  // "wall", ...; "" for kNone
std::optional<StructureClass> ParseStructureClass(const std::string& name);

// Per face: part of a storey's walking surface (horizontal, either winding, within 5 cm of a
// floor level of geometry/floors.h) or of a smooth surface of at least 5 m² (connected faces
// sharing a vertex, welded within 1 cm, whose normals differ by less than 10°). No object of
// sg3d's classes has a smooth surface that large (a king-size bed's top is 4.2 m²).
// Linear in faces.
std::vector<bool> StructureFaces(const Mesh& mesh);

// Every structure face, classed. First StructureFaces' faces: a floor is a walking surface, or
// a horizontal face (|n_z| > 0.9, either winding) of a large smooth surface less than 1.8 m above
// the floor level below it (a step, a raised floor); a ceiling is such a face higher up; a wall
// is any other face of a large smooth surface (vertical or sloped). Then what a noisy scan's
// scattered normals keep out of large smooth surfaces: faces within 5 cm of a storey's floor or
// ceiling height with |n_z| > 0.6 or all three vertices that near are floor or ceiling, and the
// faces of vertical planes that reach up to the storey's ceiling are wall (a strip beside a door
// too; furniture stops short); then a face still unclassed takes the class of 60 % of the area
// around it.
// kNone for the faces that are no structure. `core`, if given, is set to StructureFaces (the
// first rule's faces): what the project stage keeps out of objects.
std::vector<StructureClass> StructureClasses(const Mesh& mesh, std::vector<bool>* core = nullptr);

}  // namespace sg3d
