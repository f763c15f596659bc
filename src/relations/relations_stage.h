// Stage 8, relations (docs/ATTRIBUTES.md): the dense camera-independent
// relationships, one `object_pair` / `room_pair` row per unordered pair (a < b), with support
// ("a on b") and containment ("a inside b") from the pieces' boxes, and the boxes themselves in
// the R*Tree tables `object_box` and `room_box` (docs/QUERY.md). Parent
// building and parent space are columns (room.building_id, object.room_id, camera.room_id);
// same parent room and relative magnitude are read through the views of the same names.
#pragma once

#include <string>

#include "db/stage_scope.h"

namespace sg3d {

struct RelationsOptions {
  bool surface_distance = true;  // minimum surface distance of every object pair
  // a is on b: flat faces of b within `support_tolerance` m of a's bottom (above or below)
  // cover at least `support_overlap` of a's plan footprint (its box in x, y).
  double support_tolerance = 0.05;
  double support_overlap = 0.3;
  // a is inside b: a's box within b's grown by `containment_tolerance` m on every side, smaller,
  // and faces of b above a's top cover `support_overlap` of a's footprint.
  double containment_tolerance = 0.02;
  void Check() const;  // fails naming the option out of range
  std::string ToJson() const;
  static RelationsOptions FromJson(const std::string& text);  // ToJson's text back
};

struct RelationsResult {
  size_t object_pairs = 0, room_pairs = 0;
  size_t supports = 0, containments = 0;  // pairs with one on, one inside the other
};

// Needs the attributes stage (volumes, sizes, floor areas) and the rooms stage (parents).
RelationsResult RunRelations(db::StageScope& scope, const RelationsOptions& options);

}  // namespace sg3d
