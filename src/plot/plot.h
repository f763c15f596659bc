// Pictures of a database (sg3d plot): a floor plan, and a panorama with its instances.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"

namespace sg3d {

struct PlanOptions {
  double pixels_per_metre = 80;
};

// What a floor plan shows, in world metres (x east, y north): each room's floor triangles and the
// wall triangles that stand above the furniture, each object's oriented-box footprint, each
// camera's position and heading (its centre column). Read once, drawn as a PNG here and as SVG
// by sg3d serve.
struct PlanRoom {
  int64_t id = 0;
  std::string name, category;  // category "" when unknown
  std::optional<double> confidence;
  std::vector<Eigen::Vector2d> floor;       // triangles: 3 points each
  std::vector<Eigen::Vector2d> walls;       // triangles: 3 points each
  std::optional<Eigen::Vector2d> label_at;  // the floor's area-weighted centre
};
struct PlanObject {
  int64_t id = 0;
  std::string cls;
  Eigen::Vector2d centre;
  std::array<Eigen::Vector2d, 4> corners;
};
struct PlanCamera {
  int64_t id = 0;
  std::string name;
  Eigen::Vector2d at, forward;  // forward: unit, the panorama's centre column
  bool pinhole = false;         // a posed image, drawn as its field of view, unnamed
  double fov_deg = 360;         // horizontal
};
struct FloorPlan {
  std::string building;
  int number = 0;
  int64_t floor_id = 0;
  Eigen::AlignedBox2d bounds;  // of the rooms' faces
  std::vector<PlanRoom> rooms;
  std::vector<PlanObject> objects;
  std::vector<PlanCamera> cameras;
};
// Fails naming the database and the floors there are when floor `number` is not one of them.
FloorPlan ReadFloorPlan(db::Database& db, int number);

// The RGB colour (0-255) a room of this scene category is filled with ("" : unknown), and an
// object's colour by its id: the same in the PNG plans and on the web page.
std::array<int, 3> CategoryRgb(const std::string& category);
std::array<int, 3> InstanceRgb(int64_t id);

// A room's floor (triangles, 3 points each, world metres) as the closed rings of its outline,
// holes included (fill them even-odd), traced on a raster of `cell` metres and simplified to a
// cell: what the web page draws instead of thousands of triangles (a 40-room plan's paths went
// from 1.6 MB to a few tens of kB). Gaps narrower than a cell close.
std::vector<std::vector<Eigen::Vector2d>> FloorOutline(const std::vector<Eigen::Vector2d>& triangles,
                                                       double cell = 0.02);
// The walls (vertical triangles, seen from above as the segment between their two farthest
// points) as the rings of strokes `width` metres wide, on the same raster.
std::vector<std::vector<Eigen::Vector2d>> WallOutline(const std::vector<Eigen::Vector2d>& triangles,
                                                      double cell = 0.02, double width = 0.04);

// Floor `number`: rooms filled by scene category and labelled, objects outlined (oriented
// box) and labelled, cameras marked with their heading; north (+y) up. Writes a PNG.
void PlotFloorPlan(db::Database& db, int number, const std::string& png,
                   const PlanOptions& options = {});

// The camera's image with the instances of `stage` (empty: project if present, else
// aggregate, else ground_truth) filled, outlined and labelled "class #object score".
void PlotPanorama(db::Database& db, int64_t camera_id, const std::string& png,
                  const std::string& stage = "");

}  // namespace sg3d
