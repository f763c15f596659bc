// Stage 6, rooms (docs/ROOMS.md): floors, rooms and their faces, the parent
// room of every object and camera, and each room's scene category.
#pragma once

#include <string>

#include "db/stage_scope.h"
#include "rooms/segment.h"

namespace sg3d {

struct RoomsOptions {
  SegmentOptions segment;
  void Check() const { segment.Check(); }
  std::string ToJson() const;
  static RoomsOptions FromJson(const std::string& text);  // ToJson's text back
};

struct RoomsResult {
  size_t floors = 0, rooms = 0, faces = 0, objects_placed = 0, cameras_placed = 0;
  bool given = false;  // the scan's rooms were kept
  size_t merges = 0;   // people's merges made again on the new rooms (edits/merge.h)
};

// Replaces earlier automatic rooms and floors inside `scope`. Rooms that came with the
// scan (room.source = 'scan') are kept, with their faces; only their floors and categories
// are filled in.
RoomsResult RunRooms(db::StageScope& scope, const RoomsOptions& options);

}  // namespace sg3d
