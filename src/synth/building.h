// The synthetic building: floor plan, furniture, cameras and distractors, with the exact
// geometry built into a Builder. Internal to synth/.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "synth/builder.h"
#include "util/random.h"

namespace sg3d::synth {

struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double Width() const { return x1 - x0; }
  double Depth() const { return y1 - y0; }
  double Area() const { return Width() * Depth(); }
  Rect Grow(double m) const { return {x0 - m, y0 - m, x1 + m, y1 + m}; }
  bool Overlaps(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
  bool Inside(const Rect& o) const { return x0 >= o.x0 && y0 >= o.y0 && x1 <= o.x1 && y1 <= o.y1; }
};

inline constexpr double kWallThickness = 0.05;  // m, each room's wall slab (two make a wall)
inline constexpr double kDoorHeight = 2.1;      // m, floor to lintel

// A door in one of a room's walls: edge 0 west (x = x0), 1 east (x1), 2 south (y0), 3 north
// (y1); [a, b] along the edge's coordinate (y for west/east, x for south/north).
struct Door {
  int edge = 0;
  double a = 0, b = 0;
};

struct RoomPlan {
  int floor = 0;
  double z0 = 0;  // floor height, m
  Rect rect;      // outer rectangle (walls inside it)
  std::string category;
  std::vector<Door> doors;
};

struct ObjectPlan {
  std::string cls;  // COCO class name
  int room = 0;     // index into rooms
};

struct CameraPlan {
  int room = 0;
  Pose pose;  // true world_from_camera
};

struct Distractor {
  std::string kind;        // mirror | picture
  std::string looks_like;  // for a picture: the class it depicts; empty for a mirror
  int room = 0;
  Eigen::Vector3d corners[4];  // counter-clockwise seen from the room, world m
};

struct BuildingOptions {
  int floors = 1;
  int rooms_per_floor = 6;
  double storey_height = 3.0;   // m, floor to floor
  double ceiling_height = 2.7;  // m, floor to ceiling
  double max_edge = 0.2;        // m, tessellation of walls, floors, furniture
  double fragmentation = 0.03;  // probability that a surface patch is detached
  bool mirror = true;
  bool picture = true;
  int max_cameras_per_room = 3;
};

struct Building {
  Builder builder;
  std::vector<RoomPlan> rooms;
  std::vector<ObjectPlan> objects;  // FaceTag::object is index + 1
  std::vector<CameraPlan> cameras;
  std::vector<Distractor> distractors;
  std::vector<Eigen::Vector3d> lights;  // one point light per room, world m
  explicit Building(Random* random, const BuildingOptions& o)
      : builder(random, o.max_edge, o.fragmentation) {}
};

// Deterministic for the state of `random`.
void GenerateBuilding(const BuildingOptions& options, Random* random, Building* building);

}  // namespace sg3d::synth
