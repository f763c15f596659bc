// The datasets' pose and file-name conventions, in one place for the readers (datasets/*.cc)
// and for `sg3d synth --layout`, which writes synthetic buildings in each layout
// (docs/DATASETS.md).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "geometry/camera.h"

namespace sg3d {

// The readers' small shared helpers: the value of `key` in a (key, value) table ("" if none),
// and `text` split at every `sep` (empty fields kept).
using NameTable = std::vector<std::pair<std::string, std::string>>;
std::string LookupName(const NameTable& table, const std::string& key);
std::vector<std::string> SplitOn(const std::string& text, char sep);
// Whether a file a dataset's own records name is there; false, not an exception, for a name the
// file system cannot hold (too long, a NUL): such a record names no file we have.
bool FileExists(const std::string& path);
// Whether a file a reader made in its work folder (a stitched panorama, a frame out of a .sens)
// is there and no older than any of its inputs: then it is reused.
bool NewerThanAll(const std::string& made, const std::vector<std::string>& inputs);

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
const NameTable& Stanford2d3dsClasses();
const NameTable& Stanford2d3dsRoomTypes();

}  // namespace sg3d

namespace sg3d {

// Matterport3D (docs/DATASETS.md). Skybox k (0 up, 1 the flat camera's yaw-5 view, 2 right,
// 3 behind, 4 left, 5 down) of a panorama whose sg3d frame is skybox 1's in OpenCV axes:
// the rotation taking a direction of the panorama's frame to skybox k's (OpenCV axes: x right,
// y down, z forward; each face a 90° pinhole with a centred principal point).
Eigen::Matrix3d MatterportSkyboxFromPanorama(int k);
// The panorama's world_from_camera from the camera → world matrix of its image i1_5 (the
// Matterport camera looks along −z with y up) and its centre.
Pose MatterportPanoramaPose(const Eigen::Matrix3d& i1_5_to_world, const Eigen::Vector3d& centre);
// The inverse: i1_5's camera → world rotation for a panorama's pose.
Eigen::Matrix3d MatterportI15ToWorld(const Pose& panorama);
// A region label's scene category ("" where sg3d's vocabulary has none), and an object's COCO
// class from its raw label and mpcat40 name ("" for structure and classes COCO lacks).
std::string MatterportRegionCategory(const std::string& label);
std::string MatterportCocoClass(const std::string& raw_label, const std::string& mpcat40);
// The tables behind them, for docs and the synthetic layout: (region code, scene category),
// (raw label, COCO class), (mpcat40 name, COCO class).
const NameTable& MatterportRegionTable();
const NameTable& MatterportRawLabelTable();
const NameTable& MatterportMpcat40Table();

}  // namespace sg3d

namespace sg3d {

// ZInD: a panorama's local layout frame (camera at the origin, units of the camera's height,
// z up; left-handed: its azimuth is atan2(−x, y)) goes to the floor plan by
// g = scale · Rot(rotation°) · local + translation, and the plan to sg3d's world by
// (x, y) → metres_per_coordinate · (x, −y), which makes it right-handed.
Pose ZindCameraPose(double rotation_deg, const Eigen::Vector2d& world_xy, double camera_z);
double ZindRotationOf(const Pose& pose);  // the inverse: the rotation of a (level) pose
Eigen::Vector2d ZindPlanFromWorld(const Eigen::Vector2d& world_xy);  // metres → plan units · mpc
// A room label's scene category (keywords, first match; "" for none) and the table behind it.
std::string ZindRoomCategory(const std::string& label);
const NameTable& ZindLabelTable();

// nerfstudio: transforms.json's transform_matrix is camera → world with OpenGL's camera axes
// (x right, y up, z backwards); sg3d's camera is it with y and z negated.
Pose NerfstudioPoseToSg3d(const Eigen::Matrix4d& camera_to_world);
Eigen::Matrix4d Sg3dPoseToNerfstudio(const Pose& pose);

}  // namespace sg3d
