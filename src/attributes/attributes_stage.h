// Stage 7, attributes (docs/ATTRIBUTES.md): the geometric attributes of every
// object, room and the building, and the voxel occupancy on a building-wide grid.
#pragma once

#include <string>

#include "db/stage_scope.h"

namespace sg3d {

struct AttributesOptions {
  double voxel_size = 0.1;  // m, edge of the building-wide voxel grid
  void Check() const;
  std::string ToJson() const;
  static AttributesOptions FromJson(const std::string& text);  // ToJson's text back
};

struct AttributesResult {
  size_t objects = 0, rooms = 0, voxels = 0;
};

// Recomputes every attribute inside `scope` (class, material and textures are left alone:
// they come from detection or from people).
AttributesResult RunAttributes(db::StageScope& scope, const AttributesOptions& options);

}  // namespace sg3d
