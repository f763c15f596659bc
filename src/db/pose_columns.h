// Camera poses as stored in `camera`: seven columns px, py, pz, qw, qx, qy, qz (world_from_camera).
#pragma once

#include "db/database.h"
#include "geometry/camera.h"

namespace sg3d::db {

// The pose in columns first .. first + 6 of the current row.
inline Pose PoseColumns(const Statement& s, int first) {
  Pose p;
  p.position = {s.Double(first), s.Double(first + 1), s.Double(first + 2)};
  p.rotation = Eigen::Quaterniond(s.Double(first + 3), s.Double(first + 4), s.Double(first + 5),
                                  s.Double(first + 6));
  return p;
}

}  // namespace sg3d::db
