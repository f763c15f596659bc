// Stage 8, relations (docs/ATTRIBUTES.md): the dense camera-independent
// relationships, one `object_pair` / `room_pair` row per unordered pair (a < b). Parent
// building and parent space are columns (room.building_id, object.room_id, camera.room_id);
// same parent room and relative magnitude are read through the views of the same names.
#pragma once

#include <string>

#include "db/stage_scope.h"

namespace sg3d {

struct RelationsOptions {
  bool surface_distance = true;  // minimum surface distance of every object pair
  void Check() const {}          // every value is valid
  std::string ToJson() const;
  static RelationsOptions FromJson(const std::string& text);  // ToJson's text back
};

struct RelationsResult {
  size_t object_pairs = 0, room_pairs = 0;
};

// Needs the attributes stage (volumes, sizes, floor areas) and the rooms stage (parents).
RelationsResult RunRelations(db::StageScope& scope, const RelationsOptions& options);

}  // namespace sg3d
