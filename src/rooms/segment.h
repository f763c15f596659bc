// Floors and automatic room segmentation of a building mesh (docs/ROOMS.md).
// World frame, metres, z up.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/floors.h"
#include "geometry/mesh.h"

namespace sg3d {

struct SegmentOptions : FloorOptions {
  double cell = 0.1;            // m, free-space grid
  double wall_band_low = 1.3;   // m above the floor: faces in this band are walls (doors
  double wall_band_high = 2.0;  // are open below 2 m, furniture is mostly below 1.3 m)
  // The band's top follows the storey's measured ceiling height h: min(wall_band_high,
  // wall_band_ceiling_share · h), so that lower doors under lower ceilings (1.9 m under 2.4 m)
  // stay open. 0 turns it off.
  double wall_band_ceiling_share = 0.7;
  double passage_width = 1.0;  // m: openings up to this width (doors) separate rooms
  double min_room_area = 0.25;  // m^2: smaller rooms join the neighbour they share most with
                               // (a closet or a pantry is 0.5 m^2 and up)
  double floor_closing = 0.3;  // m: floor gaps (holes, under furniture) up to this are filled
  void Check() const;
};

// One storey's free-space grid: cell (i, j) covers x in [x0 + i c, x0 + (i + 1) c), likewise y.
struct FloorGrid {
  double x0 = 0, y0 = 0, cell = 0.1;
  int width = 0, height = 0;
  std::vector<int32_t> region;   // room index of each free cell, −1 elsewhere
  std::vector<int32_t> nearest;  // room index of the nearest free cell, −1 if there is none
  int32_t At(const std::vector<int32_t>& g, double x, double y) const;
};

struct RoomSegmentation {
  std::vector<FloorLevel> floors;
  std::vector<FloorGrid> grids;    // one per floor
  std::vector<int> room_floor;     // floor index of each room
  std::vector<int32_t> face_room;  // room index of each face, −1 for none
  std::vector<int> face_floor;     // floor index of each face, −1 below the lowest
  size_t NumRooms() const { return room_floor.size(); }
  // Floor index holding height z (−1 below the lowest floor).
  int FloorOf(double z) const;
  // Parent room of a point (a camera): the room whose free space holds it, else the nearest.
  int32_t RoomAt(const Eigen::Vector3d& p) const;
};

// Per floor: free cells = floor surface (closed) not covered by wall-band faces; door cells =
// free cells under a lintel (faces between the band's top and the ceiling); seeds = cores,
// cells farther than passage_width / 2 from any obstacle, and the spaces that doors close off
// which hold no core (closets, pantries, narrow corridors) of at least min_room_area; a
// watershed over the distance grows the seeds back to the walls. Faces take the room of the
// cell in front of them.
RoomSegmentation SegmentRooms(const Mesh& mesh, const SegmentOptions& options);

// The same grids and face floors for rooms given per face (a scan's room labels, −1: none):
// each room's region is the footprint of its floor faces.
RoomSegmentation RoomsFromLabels(const Mesh& mesh, const std::vector<int32_t>& face_room,
                                 int num_rooms, const SegmentOptions& options);

}  // namespace sg3d
