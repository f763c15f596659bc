// A scan's per-face room labels (scan.json "rooms", docs/SCAN_FORMAT.md): one line per face of
// the mesh, in face order, holding the room's name, or "-" (or nothing) for no room; a tab and
// a scene category may follow the name, the same on every line of that room that gives one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sg3d {

struct RoomLabels {
  std::vector<std::string> names;       // distinct rooms, in order of first appearance
  std::vector<int32_t> face_room;       // index into names per face, −1 for none
  std::vector<std::string> categories;  // per room: its scene category, "" if none given
  std::vector<size_t> category_lines;   // per room: the line that gave it (0: none)
};

// Fails naming the file and line on a count that differs from `num_faces`. `column` names the
// second column in messages. The truth's per-face object labels use the same format (a class
// in the second column).
RoomLabels ReadRoomLabels(const std::string& path, size_t num_faces,
                          const char* column = "scene category");

}  // namespace sg3d
