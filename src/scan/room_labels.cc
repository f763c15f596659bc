#include "scan/room_labels.h"

#include <fstream>
#include <map>

#include "util/error.h"
#include "util/limits.h"

namespace sg3d {

RoomLabels ReadRoomLabels(const std::string& path, size_t num_faces, const char* column) {
  std::ifstream in(path);
  if (!in) Fail(path, ": cannot open the room label file");
  RoomLabels out;
  out.face_room.reserve(num_faces);
  std::map<std::string, int32_t> index;
  std::string line;
  size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t a = line.find_first_not_of(" \t"), b = line.find_last_not_of(" \t");
    line = a == std::string::npos ? "" : line.substr(a, b - a + 1);
    if (n > num_faces) {
      if (line.empty()) continue;  // trailing blank lines
      Fail(path, ": line ", n, ": more labels than the mesh's ", num_faces, " faces");
    }
    std::string category;
    if (const size_t tab = line.find('\t'); tab != std::string::npos) {
      category = line.substr(tab + 1);
      line.erase(tab);
      auto trim = [](std::string* t) {
        const size_t a = t->find_first_not_of(" \t"), b = t->find_last_not_of(" \t");
        *t = a == std::string::npos ? "" : t->substr(a, b - a + 1);
      };
      trim(&line);
      trim(&category);
    }
    if (line.empty() || line == "-") {
      if (!category.empty()) {
        Fail(path, ": line ", n, ": a ", column, " ('", category, "') for a face with no label");
      }
      out.face_room.push_back(-1);
      continue;
    }
    auto [it, added] = index.emplace(line, static_cast<int32_t>(out.names.size()));
    if (added) {
      out.names.push_back(line);
      out.categories.emplace_back();
      out.category_lines.push_back(0);
      if (static_cast<int64_t>(out.names.size()) > limits::kMaxRooms) {
        Fail(path, ": line ", n, ": more than ", limits::kMaxRooms,
             " distinct room labels, the limit of rooms per building (one label per room, not"
             " per face)");
      }
    }
    out.face_room.push_back(it->second);
    if (!category.empty()) {
      std::string& known = out.categories[it->second];
      if (known.empty()) {
        known = category;
        out.category_lines[it->second] = n;
      } else if (known != category) {
        Fail(path, ": line ", n, ": '", line, "' has ", column, " '", known, "' (line ",
             out.category_lines[it->second], ") and '", category, "'");
      }
    }
  }
  if (out.face_room.size() != num_faces) {
    Fail(path, ": has ", out.face_room.size(), " labels but the mesh has ", num_faces,
         " faces (one line per face expected)");
  }
  return out;
}

}  // namespace sg3d
