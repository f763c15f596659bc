// A scan's per-face room labels (scan.json "rooms", docs/SCAN_FORMAT.md): one line per face of
// the mesh, in face order, holding the room's name, or "-" (or nothing) for no room.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sg3d {

struct RoomLabels {
  std::vector<std::string> names;  // distinct rooms, in order of first appearance
  std::vector<int32_t> face_room;  // index into names per face, −1 for none
};

// Fails naming the file and line on a count that differs from `num_faces`.
RoomLabels ReadRoomLabels(const std::string& path, size_t num_faces);

}  // namespace sg3d
