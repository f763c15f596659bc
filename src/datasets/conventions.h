// The datasets' pose and file-name conventions, in one place for the readers (datasets/*.cc)
// and for `sg3d synth --layout`, which writes synthetic buildings in each layout
// (docs/DATASETS.md).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "geometry/camera.h"

namespace sg3d {

// Gibson: camera_poses.csv holds camera → world of a frame whose panorama centre looks along
// +y with +z up; the world is mesh.obj turned by +90° about x.
Eigen::Matrix3d GibsonWorldFromMesh();
Pose GibsonPoseToSg3d(const Eigen::Vector3d& position, const Eigen::Quaterniond& world_from_gibson);
Eigen::Quaterniond Sg3dPoseToGibson(const Pose& pose);
std::string GibsonPanoramaFile(const std::string& uuid);  // relative to the model folder

}  // namespace sg3d

namespace sg3d {

// 2D-3D-S: a semantic mesh material class_instanceNum_roomType_roomNum_areaNum.
struct Stanford2d3dsLabel {
  bool valid = false;                          // false for <UNK> rooms and names of another shape
  std::string cls, instance, room_type, room;  // room: roomType_roomNum
};
Stanford2d3dsLabel ParseStanford2d3dsLabel(const std::string& material);
// The 13 classes' COCO names (where COCO has one) and the 11 room types' scene categories
// (where sg3d's vocabulary has one): (2D-3D-S name, sg3d name).
const std::vector<std::pair<std::string, std::string>>& Stanford2d3dsClasses();
const std::vector<std::pair<std::string, std::string>>& Stanford2d3dsRoomTypes();

}  // namespace sg3d
