// The limits sg3d enforces at its boundaries (docs/LIMITS.md): each input is checked against
// them where it enters, and the error names the limit. Kept in one place so that the
// documentation, the checks and the tests agree.
#pragma once

#include <cmath>
#include <cstdint>
#include <string_view>

namespace sg3d::limits {

// Mesh files: counts as declared by a header (and as triangulated).
inline constexpr uint64_t kMaxVertices = uint64_t{1} << 31;
inline constexpr uint64_t kMaxFaces = uint64_t{1} << 31;
// Every coordinate (mesh vertices, camera positions, look-at points), metres from the origin.
// Buildings are at most a few kilometres across; far larger values are unit or parse errors,
// and ray casting loses its precision (and Embree its assertions) long before 1e19.
inline constexpr double kMaxCoordinate = 1e6;
// Images (panoramas, frames, query cameras): pixels a side and in all. The pixel cap is a
// 4096 × 2048 panorama (2D-3D-S's size); one query camera costs about 1 GB and several
// seconds there, so the cap is set by cost, not by format.
inline constexpr int kMaxImageSide = 8192;
inline constexpr int64_t kMaxImagePixels = int64_t{1} << 23;
// Pinhole intrinsics, pixels: a focal length below 1e-3 px or above 1e7 px, or a principal
// point further than 1e6 px from the image, describes no camera.
inline constexpr double kMinFocal = 1e-3;
inline constexpr double kMaxFocal = 1e7;
inline constexpr double kMaxPrincipalOffset = 1e6;
// Dense pair tables (object_pair, room_pair): n (n − 1) / 2 rows for n nodes.
inline constexpr int64_t kMaxPairs = 20'000'000;
// Rooms a building may have (given with a scan or segmented).
inline constexpr int64_t kMaxRooms = 5000;
// Nesting of JSON read from outside (dataset files, scan.json, COCO results, camera JSON,
// manifests, request bodies): deeper input is refused while it is parsed. sg3d's own files
// nest under 10 levels.
inline constexpr int kMaxJsonDepth = 64;
// Faces of a mesh a reader builds from room layouts (ZInD): a home of 200 m² makes about 40 000
// at 0.25 m; more than this (rooms of 1e5 m within the coordinate limit) is refused before the
// memory goes (each face costs about 50 bytes while it is built).
inline constexpr uint64_t kMaxLayoutFaces = 5'000'000;

// The checks themselves, shared by scan.json and the query layer's cameras.
inline bool ImageSizeWithin(int64_t w, int64_t h) {
  return w > 0 && h > 0 && w <= kMaxImageSide && h <= kMaxImageSide && w * h <= kMaxImagePixels;
}
inline bool FocalWithin(double f) { return f >= kMinFocal && f <= kMaxFocal; }  // false for NaN
inline bool PrincipalPointWithin(double cx, double cy, int64_t w, int64_t h) {
  return std::abs(cx - w / 2.0) <= kMaxPrincipalOffset &&
         std::abs(cy - h / 2.0) <= kMaxPrincipalOffset;
}

// Names that become file names (camera names, hence frame names): 1 to 200 characters, no
// control character, no path separator, not "." or "..". Returns what is wrong, or "".
inline std::string_view NameProblem(std::string_view name) {
  if (name.empty()) return "is empty";
  if (name.size() > 200) return "is longer than 200 characters";
  if (name == "." || name == "..") return "is not a name";
  for (unsigned char c : name) {
    if (c < 0x20 || c == 0x7f) return "contains a control character";
    if (c == '/' || c == '\\') return "contains a path separator (names become file names)";
  }
  return "";
}

// A path a dataset file gives relative to its own folder (ZInD's image_path): relative, with no
// ".." component and no control character, so it cannot leave the folder. Returns what is
// wrong, or "".
inline std::string_view RelativePathProblem(std::string_view path) {
  if (path.empty()) return "is empty";
  if (path.front() == '/' || path.front() == '\\') return "is absolute (it must stay in the folder)";
  size_t start = 0;
  while (start <= path.size()) {
    const size_t end = path.find_first_of("/\\", start);
    const std::string_view part = path.substr(start, end == std::string_view::npos ? end : end - start);
    if (part == "..") return "leaves its folder ('..')";
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  for (unsigned char c : path) {
    if (c < 0x20 || c == 0x7f) return "contains a control character";
  }
  return "";
}

}  // namespace sg3d::limits
