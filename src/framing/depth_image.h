// A posed RGB-D frame's depth image (docs/CHECK.md, "Depth"): where it is, through which lens,
// and its values. `sg3d check` compares it with the mesh; the project stage refines the frame's
// pose against the mesh with it (docs/MVC.md, "Depth").
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"
#include "db/readers.h"
#include "geometry/camera.h"

namespace sg3d {

// Per camera of `cameras`, its depth image's path, "" for none: the one its reader stored
// (camera.depth_path, schema 14), else one beside its image (a native scan's
// <stem>.depth.png, ScanNet's depth/<stem>.png beside color/: databases ingested before 14).
std::vector<std::string> DepthImagePaths(db::Database& db,
                                         const std::vector<db::PanoramaRow>& cameras);

struct DepthImage {
  int width = 0, height = 0;
  // The lens its pixels were taken through: the colour image's where the sizes agree, ScanNet's
  // intrinsic/intrinsic_depth.txt beside depth/, else the colour lens scaled to a depth image of
  // the colour image's shape. None: not comparable (`note` says why; `mm` is then empty).
  std::optional<PinholeModel> lens;
  std::string note;
  std::vector<uint16_t> mm;  // row-major, millimetres along the camera's z, 0: no value
};

// Reads `path` as the depth image of an image taken through `image_lens`. Throws sg3d::Error
// naming the file for one that is no 16-bit PNG or of an impossible size (checked from its
// header, before decoding).
DepthImage ReadDepthImage(const std::string& path, const PinholeModel& image_lens);

}  // namespace sg3d
